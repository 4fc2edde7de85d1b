# mmdff_ros parameters: the one source of truth for every default.
# The node declares each entry as a ROS parameter (nested keys become dotted names, e.g.
# ccot.learning_rate); `evaluate`, the benchmarks and the library (mmdff_ros.params) load this
# same file. Override with `--ros-args -p ccot.learning_rate:=0.01`, `--params-file my.yaml`
# (ROS) or `evaluate --config my.yaml` (a file in this same format, any subset of the keys).
/**:
  ros__parameters:
    # ---------------------------------------------------------------- node (ROS plumbing)
    reliable_qos: false          # inputs: RELIABLE instead of sensor-data (BEST_EFFORT) QoS
    queue_size: 10               # ApproximateTime: queue length per input topic
    slop: 0.02                   # ApproximateTime: max colour/depth stamp difference (s)
    initial_bbox: [0, 0, 0, 0]   # [x, y, w, h] colour px, top-left corner; w or h = 0: wait for ~/init_roi
    debug_image: true            # allow ~/debug_image (computed only while someone subscribes)
    diagnostics_period: 1.0      # s between /diagnostics messages
    log_throttle: 5.0            # s between repeated log lines about the same bad input

    # ---------------------------------------------------------------- tracker (ROS-free)
    device: auto                 # auto (cuda if available, else cpu) | cpu | cuda | cuda:N
    num_threads: 0               # torch intra-op threads on CPU; 0 = all cores

    # MMDFF feature model (paper Section 3.1, Figure 1)
    features:
      backbone: mobilenet_v2     # mobilenet_v2 (fast default) | vgg16 (the paper's network)
      modalities: [rgb, depth, correlated, motion]  # Table 1 ablation: [rgb] | [rgb, depth] | [rgb, depth, correlated] | all four
      weights_path: ''           # explicit weight file; '' = look in weights_cache, then the torch hub cache
      weights_cache: ''          # folder for fetched/converted weights; '' = ~/.cache/mmdff_ros
      half_precision: true       # fp16 inference on CUDA (ignored on CPU)
      flow_method: dis           # motion image optical flow: dis | farneback
      dis_preset: ultrafast      # DIS preset: ultrafast | fast | medium
      hha_gravity_interval: 30   # frames between gravity-direction re-estimates (camera tilt changes slowly)
      hha_normal_radius: 3       # R of the (2R+1)^2 least-squares normal window for the angle channel (reference: 3)

    # C-COT (Danelljan et al. 2016; paper eq. 3-7)
    ccot:
      search_area_scale: 4.5     # square search region side = sqrt(prod(target_sz * this))

    # RGB-D occlusion handling (DS-KCF style, beyond the paper)
    occlusion:
      enabled: true              # report absent / freeze updates while the target is occluded

    # Depth-aided scale (s proportional to 1/z, beyond the paper)
    depth_scale:
      enabled: true              # predict scale change from the target depth change
