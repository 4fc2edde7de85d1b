# mmdff_ros tuning constants: the tracker's internal values, measured and not meant to change per
# robot. Not ROS parameters: mmdff_ros.params.load_params merges this file with config/tracker.yaml
# for the node, `evaluate` and the library alike. docs/tuning.md says where each value comes from.
# Experiments: `evaluate --config my.yaml` takes keys of either file; the node reads another file
# in this format (any subset of the keys: the rest keep these values) with tuning_file:=my.yaml.

# Click to track (mmdff_ros.click)
click:
  max_area_fraction: 0.5     # a segment over this fraction of the image area is refused (a wall, the floor)
  jump_noise_factor: 6.0     # the click's segment breaks where neighbour cells step > this x sigma(z)
  person_part: [0.25, 0.85]  # a segment inside a detected person's box covering this share of it is a part: take the person

# A detector's boxes in assist mode (mmdff_ros.detector)
detector:
  min_appearance: 0.5        # assist: C-COT's score at the detection / the reference score, at least this
  size_tolerance: 0.2        # assist: the detection's metric size within this fraction of the target's
  depth_speed: 1.5           # assist: m/s the target's depth may have changed while hidden ...
  depth_margin: 0.15         # assist: ... plus this (m); a look-alike at another depth is refused
  match_iou: 0.3             # assist: a detection overlapping the tracked box by this IoU confirms the target there
  refine_iou: 0.3            # assist: below this IoU (and with another size) the track moves to the box; 0.3 = never
  position_margin: 0.3       # assist: m: a detection away from the box is the target within this + depth_speed x t

# The depth people detector (mmdff_ros.people; Munaro & Menegatti 2014, no learned weights)
people:
  width: [0.2, 0.7]          # m: [min width across the line of sight, max spread around the head on the floor]
  voxel: 0.06                # m: voxel and ground-grid cell side (clusters: points within about two cells on the floor are one)
  min_voxels: 30             # a person fills at least this many occupied voxels
  work_width: 160            # px: the depth image is sampled to about this width (160: 4 px steps at 640, ~2.5 cm at 3 m)

# MMDFF feature internals: optical flow, HHA encoding (mmdff_ros.features)
features:
  distilled_streams: []      # streams (depth, motion) with the distilled trunk (mobilenet_v2); [] = ImageNet
  distilled_path: ''         # distilled trunk file (its .sha256 checked); '' = the one in mmdff_ros/data/
  flow_method: dis           # motion image optical flow: dis | farneback
  dis_preset: ultrafast      # DIS preset: ultrafast | fast | medium
  hha_gravity_interval: 30   # frames between gravity-direction re-estimates (camera tilt changes slowly)
  hha_normal_radius: 3       # R of the (2R+1)^2 least-squares normal window for the angle channel (reference: 3)
  hha_gravity_width: 160     # px: full frame subsampled (nearest, integer step) to about this width for the gravity estimate
  hha_floor_percentile: 1.0  # %: floor = this percentile of the height axis (reference: 0 = raw minimum; 1 ignores flying pixels)
  hha_gravity_prior_pitch: 0.0  # deg: camera pitch (down > 0) the gravity iteration starts from

# C-COT (Danelljan et al. 2016; paper eq. 3-7) and ECO's efficiency options
ccot:
  output_sigma_factor: 0.0833333  # label sigma / sqrt(target area) (reference 1/12)
  learning_rate: 0.012       # sample-weight learning rate (CNN_HOG 0.012, ECCV2016 0.0075)
  n_samples: 50              # training samples kept in memory (gmm: mixture components L; C-COT reference 400, ECO 50)
  sample_space: gmm          # gmm (ECO: merged into n_samples components) | lowest_prior (C-COT)
  skip_after_frame: 10       # ... but train on every update before this frame (ECO 10)
  projection: true           # factorized convolution (ECO): filter on compressed_dim channels (C-COT: false)
  compressed_dim: [16, 32]   # channels per block after projection (ECO 16 shallow / 64 deep)
  projection_reg: 0.0000001  # lambda of ||P||^2 in the first-frame joint optimisation (ECO 1e-7)
  precond_proj_param: 35.0   # preconditioner weight of the projection part (ECO 35)
  init_gn_iter: 5            # projection: Gauss-Newton steps in frame 1, each ceil(init_cg_iter / this) CG iterations (ECO 10)
  init_cg_iter: 50           # CG iterations in frame 1, in total over the GN steps (C-COT reference 100)
  cg_iter: 5                 # CG iterations per later frame (reference 5)
  cg_forgetting_rate: 5.0    # rho /= (1 - lr)^this before each frame (CNN_HOG 5, ECCV2016 10)
  precond_data_param: 0.7    # preconditioner: weight of per-channel vs channel-mean energy (CNN_HOG 0.7)
  precond_reg_param: 0.02    # preconditioner: weight of the regularisation energy (CNN_HOG 0.02)
  reg_window_edge: 0.01      # spatial regularisation window value at the target edge (reference 10e-3)
  reg_window_min: 0.0001     # its minimum, at the target centre (reference 1e-4)
  reg_window_power: 2.0      # its polynomial degree (reference 2)
  reg_sparsity_threshold: 0.05  # drop window DFT entries below this fraction of the max (reference 0.05)
  number_of_scales: 3        # scales searched by detect() (reference 5; the tracker may pass its own factors)
  scale_step: 1.02           # ratio between neighbouring scales (reference 1.02)
  newton_iterations: 5       # Newton steps refining the score maximum (reference 5)
  interpolation_bicubic_a: -0.75  # Keys cubic kernel parameter of the implicit interpolation (reference -0.75)
  reuse_detection_sample: true  # train on the Fourier-shifted detection sample, no 2nd extraction (ECO; reference: false)
  outside_features: mean_if_cut  # feature cells beyond the image border: mean_if_cut | replicate (C-COT)

# RGB-D occlusion handling (DS-KCF style; "ref" = the DS-KCF value). Score thresholds are
# ratios of the median of the last score_window confident C-COT scores.
occlusion:
  box_enlarge: 0.05          # box grown by this fraction before the depth histogram (ref 0.05)
  frame_min_valid_fraction: 0.05  # a frame with less valid depth than this fraction is a frame without depth
  max_samples: 4096          # depth samples per box at most (integer stride), bounds the cost on big boxes
  init_bin_width: 0.05       # m: histogram bin on the first frame (ref 50 mm)
  noise_model: [2.3, 0.00055, 0.00000235]  # sigma(z) = a + b z + c z^2, mm with z in mm (Kinect, ref)
  noise_bin_factor: 2.5      # bin width = max(this * sigma(z), target std); also the target-std floor (ref 2.5)
  min_peak_height: 0.02      # histogram peaks must reach this fraction of the highest bin (ref 0.02 init, 0.005 per frame)
  min_peak_distance: 3       # bins between histogram peaks at least (ref 5 init, 3 per frame)
  min_region_fraction: 0.09  # clusters smaller than this fraction of the box are not significant (ref 0.09)
  min_valid_fraction: 0.1    # below this fraction of valid depth in the box: no depth evidence
  update_std: 3.0            # nearest cluster within this many target std of the stored depth: model updates (ref 3)
  match_std: 2.5             # else the cluster within this many std is the (partly occluded) target (ref 2.5)
  occluder_std: 1.5          # occluder = nearer than target depth - this * std, outside the target cluster (ref 1.5)
  min_tolerance: 0.1         # m: floor of the depth tolerances above (not in ref: frame drops at 2 CPU cores, RealSense noise)
  init_centre_fraction: 0.5  # first frame: the target cluster covers min_region_fraction of this central part
  depth_prediction_max: 0.5  # s: the target depth's constant-velocity prediction looks this far ahead at most
  occluder_threshold: 0.35   # occluder fraction p above which the target counts as occluded (ref 0.35)
  holes_as_occluder: true    # valid depth lost since the last model update adds to p (not in ref)
  score_window: 50           # frames: confident scores in the running median (the reference score)
  occlusion_score_ratio: 0.5 # enter OCCLUDED if p > occluder_threshold and score < this * reference (ref 0.4 absolute)
  visible_score_ratio: 0.25  # OCCLUDED: box still reported if score >= this * ref and target depth seen
  visible_reach: 0.5         # ... and the candidate within this x the target's side of the prediction
  resume_score_ratio: 0.5    # leave OCCLUDED/LOST: score >= this * ref, target depth found, p <= threshold
  resume_score_ratio_no_depth: 0.7  # the same when the box has no depth evidence: appearance alone, stricter
  update_score_ratio: 0.3    # C-COT trains only if score >= this * ref (not in ref)
  lost_score_ratio: 0.3      # TRACKING -> LOST after lost_low_score_frames consecutive scores below this * ref (not in ref)
  hold_score_ratio: 0.15     # a frame without depth: a peak below lost_score_ratio holds the box down to this * ref, else absent
  lost_low_score_frames: 10  # frames
  min_inside_fraction: 0.95  # a candidate less inside the image, low score, no target depth: LOST
  depth_reseed_frames: 10    # confident frames at a disagreeing depth before the depth model re-seeds
  target_gone_s: 2.0         # s: TRACKING -> LOST after this long with no target depth nor confident score
  still_noise_factor: 3.0    # a box's depth changed by at most this x sigma(z) did not move
  still_fraction: 0.9        # a box not moving over this fraction of its valid depth shows still content
  reacquire_frames: 15       # LOST: frames of steady depth and enough score before TRACKING (0 = never)
  peaks: 3                   # response peaks per sample ranked by depth (DS-KCF bestResponses); 1 = the maximum
  peak_score_ratio: 0.5      # a lower peak on unoccluded target depth wins if it scores this x the maximum
  depth_drift_speed: 0.2     # m/s: depth tolerances widen by this x the time since the target was seen
  depth_drift_max: 0.3       # m: ... up to this much
  occluded_search_factor: 2.0  # search area multiplier while OCCLUDED (re-detection)
  lost_search_factor: 3.0    # search area multiplier while LOST

# Re-detection while OCCLUDED / LOST: the enlarged search area tiled by samples
redetection:
  tile_spacing: 0.5          # tile centre spacing, fraction of the search-region side
  tiles_per_frame: 2         # tiles evaluated per frame besides the last and the predicted position
  motion_prediction_frames: 30  # the search centre follows the target's last velocity for at most this many frames (0 = stay)
  velocity_smoothing: 0.2    # weight of the newest velocity (px/s from the stamps) in its running average (trained frames only)
  predict_every_frame: true  # search at the constant-velocity prediction on every frame
  speed_search_gain: 0.5     # the prediction's uncertainty: this x the predicted displacement (px) ...
  speed_search_max: 2        # ... at tile_spacing, at most this many (0 = the predicted centre alone)

# Depth-aided scale (s proportional to 1/z; DS-KCF, continuous variant)
depth_scale:
  smoothing: 0.7             # weight of the new z_ref/z in the log-domain running average (1 = no smoothing)
  min_factor: 0.2            # scale factor relative to the reference frame clamped to [min, max_factor]
  max_factor: 5.0            # upper clamp of that factor

# Depth segmentation of the target region (DS-KCF, CSR-DCF-RGBD++ / OTR depth masks)
segmentation:
  roi_margin: 0.5            # the region searched: the predicted box grown by this fraction of its size on each side
  work_pixels: 25000         # the region is subsampled (nearest, integer step) to about this many cells
  band_std: 4.0              # depth band around the model depth: +- max(this x model std, band_min)
  band_min: 1.0              # m: floor of that band
  jump_relative: 0.06        # a depth step between neighbour cells above this x z breaks the region
  jump_min: 0.2              # m: floor of that step
  jump_noise_factor: 0.0     # a step above this x sigma(z) breaks the region too (0 = off)
  floor_margin: 0.03         # m: cells lower than this above the floor plane (median-filtered depth) are floor
  min_floor_support: 0.05    # the floor plane is used only if this fraction of the valid frame lies on it
  support_planes: 3          # RANSAC support planes cut off the region (table, shelf, wall; 0: floor alone)
  plane_margin: 0.015        # m: cells nearer a support plane than max(this, plane_noise_factor x sigma(z)) lie on it
  plane_noise_factor: 1.0    # ... sigma(z) (occlusion.noise_model)
  plane_min_support: 0.1     # a plane is a support only if this fraction of the region outside the box lies on it ...
  plane_min_facing: 0.15     # ... and faces the camera: |cos| of its normal to the ray >= this
  plane_max_inside: 0.35     # ... and at most this fraction of the box lies on or behind it
  plane_refit_interval: 1    # frames: RANSAC on one frame of so many, planes followed in between
  growth: 0.3                # a region outgrowing the predicted box by more than this fraction per side is cut
  cut_closeness: 0.5         # cut cost per box length of distance from the box edge (vs. the weakest line's fill)
  min_std: 0.1               # m: floor of the depth std in the depth agreement exp(-d^2 / 2 s^2)
  min_confidence: 0.3        # segments with a lower depth x extent agreement are implausible (filter box kept)
  min_fill: 0.1              # segments covering less than this fraction of the predicted box are implausible
  rigid_frames: 10           # the target is rigid once this many plausible segments kept their shape ...
  rigid_tolerance: 0.25      # ... within this log range (20th-80th percentile)
  blend_weight: 0.8          # weight of the segment's extent in the reported box at full agreement
  min_measured_fraction: 0.5 # no segment when less of the predicted box has measured depth
  colour_bins: 16            # CSR-DCF's colour histograms of the target and its surroundings: levels per RGB channel
  colour_rate: 0.04          # weight of the newest segment in those running histograms (CSR-DCF's 0.04)
  colour_threshold: 0.4      # columns / rows of low P(target | colour) - this are trimmed off
