# The paper's setting: all four MMDFF streams and the C-COT core (Danelljan et al. ECCV 2016)
# without ECO's efficiency options, for the Table 1 ablation: `evaluate --config config/ccot_paper.yaml ...` or
# `ros2 run mmdff_ros tracker --ros-args --params-file config/ccot_paper.yaml`.
/**:
  ros__parameters:
    tuning_file: ccot_paper_tuning.yaml  # C-COT's own constants (installed beside this file)
    features:
      modalities: [rgb, depth, correlated, motion]   # RGB, depth, RGB-depth correlated, motion
    ccot:
      train_skipping: 1          # train the filter on every update
