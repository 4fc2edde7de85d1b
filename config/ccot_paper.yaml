# The paper's setting: all four MMDFF streams and the C-COT core (Danelljan et al. ECCV 2016)
# without ECO's efficiency options, for the Table 1 ablation: `evaluate --config config/ccot_paper.yaml ...` or
# `ros2 run mmdff_ros tracker --ros-args --params-file config/ccot_paper.yaml`.
/**:
  ros__parameters:
    features:
      modalities: [rgb, depth, correlated, motion]   # RGB, depth, RGB-depth correlated, motion
    ccot:
      projection: false          # full fused channels, no factorized convolution
      train_skipping: 1          # train the filter on every update
      sample_space: lowest_prior # N samples, the lowest prior weight replaced
      init_cg_iter: 100          # C-COT's first-frame CG iterations
