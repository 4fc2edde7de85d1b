# mmdff_ros ROS parameters: what a user of the node changes, each declared with these defaults.
# Nested keys become dotted names (detector.mode). Override with `--ros-args -p slop:=0.03`,
# `--params-file my.yaml` or `evaluate --config my.yaml` (any subset of the keys).
# The tracker's tuning constants (C-COT, occlusion model, segmentation, feature internals) are
# in config/tuning.yaml (docs/tuning.md says where each value comes from); the node reads another
# file of them with tuning_file:=/path/to/tuning.yaml. docs/parameters.md lists both files.
/**:
  ros__parameters:
    # ---------------------------------------------------------------- node (ROS plumbing)
    image_transport: raw         # colour input: raw (Image) | compressed (<color topic>/compressed)
    depth_image_transport: raw   # depth input: raw (Image) | compressedDepth (PNG or RVL)
    input_qos: auto              # reliability: auto (follows the publishers) | reliable | best_effort
    queue_size: 10               # ApproximateTime: queue length per input topic
    slop: 0.02                   # ApproximateTime: max colour/depth stamp difference (s)
    camera_info_wait: 0.5        # s: a pair that comes before the first valid camera_info waits this long
    initial_bbox: [0, 0, 0, 0]   # [x, y, w, h] colour px for the first frame; w or h 0: wait for ~/init_roi
    debug_image: true            # allow ~/debug_image (computed only while someone subscribes)
    diagnostics_period: 1.0      # s between /diagnostics messages
    log_throttle: 5.0            # s between repeated log lines about the same bad input
    catch_up_frames: 10          # after an init, up to this many waiting pairs in order (0 = newest only)
    frame_policy: auto           # newest (live camera) | every (recording) | auto (every with use_sim_time)
    backlog_frames: 60           # frame_policy every: pairs waiting at most (then the newest is replaced)
    worker_niceness: 5           # added to the tracking thread's nice value (0 = same priority)
    tuning_file: ''              # tuning constants over config/tuning.yaml's (a relative name: cwd, else config/)
    tf:                          # the target as a TF frame (mmdff_ros.ros.tf_broadcast)
      enabled: true              # broadcast parent_frame -> child_frame while the target is confirmed
      child_frame: tracked_target  # the target's frame (rotation identity)
      parent_frame: ''           # '' = the colour image's frame_id; a name renames that frame

    click:                       # click to track: a point starts tracking on the depth segment under it
      point_topic: color/image_raw_mouse_left  # geometry_msgs/Point in colour px (rqt_image_view); '' = none
      min_size: 16               # px: the seed square around the point; a smaller segment grows to it

    detector:                    # vision_msgs/Detection2DArray on ~/detections_in (mmdff_ros.detector)
      mode: assist               # off | init (start on the best detection) | assist (init + re-acquire)
      class_id: ''               # only detections of this class ('' = any)
      min_score: 0.5             # only detections whose best hypothesis scores at least this
      near: []                   # [u, v] px: init on the detection nearest this point; [] = best score
      stamp_tolerance: 0.005     # s: a detection set applies to the frame stamped within this of it
      source: people             # topic (~/detections_in) | people (depth people detector) | both
      people_period: 0.3         # s between people detector runs (assist; at once on a loss; 0 = every)

    people:                      # the depth people detector (mmdff_ros.people)
      height: [1.0, 2.1]         # m: a person's top above the floor within these

    # ---------------------------------------------------------------- tracker (ROS-free)
    device: auto                 # auto (cuda if available, else cpu) | cpu | cuda | cuda:N
    num_threads: 1               # torch / ONNX Runtime threads on CPU; 0 = all cores
    features:                    # MMDFF feature model (paper Section 3.1)
      backbone: mobilenet_v2     # mobilenet_v2 (fast default) | vgg16 (the paper's network)
      modalities: [rgb, depth]   # streams: rgb, depth, correlated, motion (all four: config/ccot_paper.yaml)
      weights_path: ''           # explicit weight file; '' = look in weights_cache, then the torch hub cache
      weights_cache: ''          # folder for fetched/converted weights; '' = ~/.cache/mmdff_ros
      half_precision: true       # fp16 inference on CUDA (ignored on CPU)
      engine: onnxruntime        # CPU inference: onnxruntime (~2x faster) | torch; CUDA always runs torch
    ccot:                        # C-COT (Danelljan et al. 2016); its constants: config/tuning.yaml
      search_area_scale: 4.5     # search region side = sqrt(target area) x this
      min_image_sample_size: 22500  # px^2: smaller search areas are upscaled to this area
      max_image_sample_size: 22500  # px^2: larger search areas are downscaled to this (speed vs accuracy)
      train_skipping: 6          # train the filter every this many updates (C-COT: 1; slower)
    occlusion:                   # DS-KCF-style occlusion handling; its model: config/tuning.yaml
      enabled: true              # report absent / freeze updates while occluded (false: plain C-COT)
      depth_min: 0.1             # m: depth below this is invalid (the camera's minimum range)
      depth_max: 10.0            # m: depth above this is invalid
      lost_after_frames: 60      # frames OCCLUDED before LOST (~2 s at 30 Hz)
    depth_scale:
      mode: replace              # depth-aided scale: replace (1/z) | off | combine (C-COT's scales around it)
    segmentation:
      enabled: true              # report the depth segment's extent (people); false: the filter's box
