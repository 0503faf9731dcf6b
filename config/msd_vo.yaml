# msd_vo parameters: the same file configures the offline runner
#   rosrun msd_vo kitti_odometry SEQ --output poses.txt --config config/msd_vo.yaml
# and the ROS node (launch/stereo_odometry.launch loads it into the node's private namespace).
# The values below are the built-in defaults (a test checks that they stay equal; regenerate
# with `kitti_odometry --print-config`); copy the file to tune. Sections follow the pipeline:
# detector -> descriptor -> matcher -> bucketing -> refinement -> estimator -> odometry -> window, then imu
# (the gyro-aided motion prediction, off by default).
# Units are in brackets.

detector:
  # FAST intensity threshold [grey levels]
  fast_threshold: 30
  # FAST threshold used again in grid cells with too few corners [grey levels]
  fast_threshold_low: 10
  # grid cell edge [px]
  cell_size_px: 40
  # strongest corners kept per cell
  max_corners_per_cell: 7
  # cells with fewer corners are searched again with fast_threshold_low
  min_corners_per_cell: 0
  # FAST non-maximum suppression
  nonmax_suppression: true
  # 0: absolute thresholds; > 0: they hold for this mean grey and scale with each image's [grey levels]
  threshold_reference_grey: 0.0

descriptor:
  # descriptor of the corners: msd, gsurf, surf, sift or orb (orb is binary: Hamming distance)
  type: msd
  # MSD patch side per scale [px], odd, ascending
  patch_sizes: [9, 15, 25]
  # MSD sub-regions per patch side (3 -> 3x3)
  sub_regions: 3
  # G-SURF, SURF, SIFT and ORB: side of the one square patch [px], odd (25 = MSD's largest)
  patch_size: 25

matcher:
  # randomised kd-trees in the FLANN index
  kdtree_trees: 1
  # kd-tree leaves visited per query
  kdtree_checks: 12
  # neighbours fetched per query before the geometric constraints
  knn: 8
  # weight of the image row in the kd-tree key [1/px]
  row_weight: 0.02
  # ratio test: best < ratio * second best distance (1 = off)
  ratio: 0.9
  # one-to-one matches only
  mutual_check: true
  # stereo row tolerance [px]
  max_row_difference_px: 1.0
  # largest stereo disparity [px]
  max_disparity_px: 250.0
  # temporal search radius around the predicted position [px]
  temporal_window_px: 40.0
  # temporal search radius when no motion prediction exists [px]
  initial_window_px: 200.0
  # seed of the kd-tree construction
  seed: 42

bucketing:
  # bucket width [px]
  bucket_width_px: 50
  # bucket height [px]
  bucket_height_px: 50
  # matches kept per bucket (0 = all)
  max_per_bucket: 2

refinement:
  # sub-pixel refinement of matched positions
  enabled: true
  # refinement patch radius [px]
  patch_radius_px: 2
  # largest integer move of a refined position [px]
  max_shift_px: 2
  # an image brighter or darker than the anchor image by this fraction or more is refined by normalised cross-correlation, not zero-mean SSD (0 = always)
  gain_change_threshold: 0.1

estimator:
  # largest number of RANSAC samples
  ransac_iterations: 200
  # samples drawn before RANSAC may stop early
  ransac_min_iterations: 50
  # RANSAC stopping confidence (1 = never stop early)
  ransac_confidence: 0.999
  # minimal triangle height of a RANSAC sample in the image [px]
  min_sample_spread_px: 5.0
  # inlier reprojection error bound [px]
  inlier_threshold_px: 1.0
  # fewer inliers fail the frame
  min_inliers: 8
  # Gauss-Newton iterations per solve
  max_iterations: 20
  # Gauss-Newton step that counts as converged
  convergence_step: 1.0e-08
  # solve / re-select inlier rounds after RANSAC
  refinement_rounds: 3
  # Huber weights in the final refinement
  robust_final: false
  # Huber kernel width [px]
  huber_threshold_px: 1.0
  # factor applied to the motion covariance at a residual of 0.2 px
  covariance_scale: 28.0
  # the factor grows as (residual / 0.2 px) to this power (0 = constant)
  covariance_residual_exponent: 3.0
  # a motion that owes more than this share of its information along some direction to one point fails (1: no check)
  max_point_information_share: 0.99
  # lower bound of the residual standard deviation in the covariance [px]
  residual_std_floor_px: 0.05
  # reference-frame pixel noise relative to current-frame noise, propagated through triangulation (0 = off)
  reference_noise_ratio: 1.0
  # final Gauss-Newton over the motion and the 3-D points with all four observations
  joint_refinement: true
  # estimate a disparity offset of the rectified pair with the motion (needs joint_refinement)
  estimate_disparity_offset: true
  # also estimate a scale error of the right image about cx, as a left/right focal length ratio gives (needs estimate_disparity_offset)
  estimate_right_scale: true
  # RANSAC random seed
  seed: 42

odometry:
  # the reference frame is kept while the median image motion is below this [px]
  reference_min_flow_px: 2.0
  # fewer corners in either image fail the frame
  min_corners: 20
  # fewer circular matches fail the frame
  min_matches: 12
  # a failed frame with this many stereo matches becomes the reference
  min_reference_stereo_matches: 60
  # variance of each motion component on a failed frame [m^2, rad^2]
  failure_variance: 1000.0
  # process the left and right image on two threads
  parallel_stereo: false
  # initial disparity offset of the rectified pair: right-image u is corrected by minus this [px]
  disparity_offset_px: 0.0
  # uncertainty (1 sigma) of the initial disparity offset [px]
  disparity_offset_std_px: 0.1
  # bound on the accumulated information of the learnt disparity offset [1/px^2]
  disparity_offset_max_information: 3000.0
  # the learnt disparity offset is applied only while it differs from disparity_offset_px by more than this [px]
  disparity_offset_min_px: 0.06
  # initial right-image scale correction: right-image u is moved by minus this times (u - cx) / cx [px]
  right_scale_px: 0.0
  # uncertainty (1 sigma) of the initial right-image scale correction [px]
  right_scale_std_px: 0.1
  # bound on the accumulated information of the learnt right-image scale correction [1/px^2]
  right_scale_max_information: 100000.0
  # the learnt right-image scale correction is applied only by what it exceeds this by [px]
  right_scale_deadband_px: 0.1

window:
  # keyframes refined together by the local bundle adjustment (1 = off: frame-to-frame only)
  window_size: 8
  # refine each observation of a track against its patch where it was born
  anchor_tracks: true
  # ... with the patch scaled by the disparity ratio, as the point looks larger or smaller
  scale_track_patches: true
  # bucketing keeps already tracked matches first (the longest tracks first)
  prefer_tracked: false
  # a track enters the refinement when this many of the window's keyframes have seen it
  min_track_keyframes: 2
  # a track with a larger reprojection error after a refinement leaves the window (0 = keep all) [px]
  outlier_threshold_px: 0.0
  # an observation with a reprojection error above this many times the window's median leaves it (0 = keep all)
  outlier_median_factor: 8.0
  # ... only in a window of at least this many points (0 = every window) [count]
  outlier_min_points: 100
  # an untracked inlier continues a window track whose point projects this close in its reference keyframe (0 = off) [px]
  rejoin_tracks_px: 1.0
  # ... if the track's patch finds the reference observation within this of the frame pair's refinement [px]
  rejoin_max_shift_px: 0.25
  # robust loss of the window's reprojection error: huber, cauchy or none
  loss: cauchy
  # scale of the robust loss [px]
  loss_scale_px: 1.0
  # solver iterations per window refinement
  max_iterations: 10
  # converged when an iteration changes the cost by less than this fraction
  function_tolerance: 0.001
  # ceres (Ceres' Levenberg-Marquardt) or own_schur (msd_vo's own, on the reduced camera system)
  solver: own_schur
  # dense_schur or sparse_schur (with window/solver ceres)
  linear_solver: dense_schur
  # fewer points seen twice (or newest-keyframe observations) keep the frame-to-frame estimate
  min_points: 20
  # a refinement moving the newest keyframe farther is refused [m]
  max_correction_m: 0.5
  # a refinement turning the newest keyframe more is refused [deg]
  max_correction_deg: 2.0
  # a refined keyframe's motion covariance from the window's marginal
  window_covariance: true
  # factor applied to the window's motion covariance at a residual of 0.2 px
  covariance_scale: 28.0
  # the factor grows as (residual / 0.2 px) to this power (0 = constant)
  covariance_residual_exponent: 3.5

imu:
  # rotation of the motion prediction from the gyro (needs gyro samples); false: constant velocity only
  enabled: false
  # camera time = IMU stamp + time_offset [s]
  time_offset: 0.0
  # longest stretch without a gyro sample that is bridged; longer: constant velocity instead [s]
  max_gap: 0.1
  # gyro samples beyond this on an axis are rejected (sensor range) [rad/s]
  max_rate: 35.0
  # weight of one frame in the gyro bias estimate: the mean of the first 1/weight frames, then an exponential average (0: no bias estimate)
  bias_adaptation: 0.01
  # frames with fewer inliers do not update the gyro bias
  bias_min_inliers: 40
  # frames whose gyro and visual rotation differ by more do not update the gyro bias [rad]
  bias_max_residual: 0.02
  # bound of the gyro bias estimate on each axis [rad/s]
  max_bias: 0.2
