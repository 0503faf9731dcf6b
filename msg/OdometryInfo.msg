# Per-frame status of msd_vo's stereo odometry, published on ~info for every
# synchronised stereo set (also for sets that were rejected before processing).
# header.stamp: the left image's stamp; header.frame_id: the odom frame.
Header header

string status            # "ok", "first_frame", "invalid_input", "too_few_corners", "too_few_matches",
                         # "ransac_failed", "not_converged", "unverifiable_motion"
string reason            # why the status is not "ok" (empty when ok)
bool ok                  # true when this frame's motion was estimated from the images
bool reference_changed   # this frame became the reference frame for the next ones
float64 disparity_offset_px  # disparity offset of the rectified pair learnt so far [px], applied beyond odometry/disparity_offset_min_px (see config/msd_vo.yaml)
float64 right_scale_px       # right-image scale correction learnt so far [px at the left image border]: the
                             # right-image u move by minus this times (u - cx) / cx, applied beyond
                             # odometry/right_scale_deadband_px (estimator/estimate_right_scale)
float64 exposure_change      # brightness of the left image over the reference keyframe's (median over the matched
                             # patches; 1 when not measured); refinements across a change of
                             # refinement/gain_change_threshold or more use normalised cross-correlation
float64 point_share          # the largest share of the motion's information along one direction that one inlier
                             # gave, [0, 1] (0 when no motion was estimated); above
                             # estimator/max_point_information_share the status is "unverifiable_motion"

# Motion prediction (centre of the temporal search window, start of the estimate, motion when lost)
string prediction          # "imu" (gyro rotation + constant-velocity translation), "constant_velocity",
                           # or "none" (first frame, no motion known yet, rejected set)
string prediction_reason   # why not "imu", e.g. "imu/enabled is false", "the gyro samples stopped 0.5 s
                           # before the frame ..."; with "imu": a note on bridged samples, or empty
float64[3] gyro_bias       # gyro bias estimate, IMU frame [rad/s]

# Sliding window (window/window_size > 1) and feature tracks
string window_status       # "off" (window_size 1, or the frame was not tracked), "refined", "not_keyframe",
                           # or the fallback that kept the frame-to-frame estimate (see window_reason)
string window_reason       # why the window kept the frame-to-frame estimate (empty otherwise)
int32 window_keyframes     # keyframes in the solved window
int32 window_points        # points in the solved window
int32 window_iterations    # solver iterations
int32 window_rejected_tracks  # tracks that left the window after it: their reprojection error exceeded
                              # window/outlier_threshold_px
int32 window_rejected_observations  # observations that left the window after it: their reprojection
                                    # error exceeded window/outlier_median_factor times the median
float64 track_age_mean     # mean track age of the inliers: frames a feature was matched through, this one
                           # included (2: seen in the reference frame and now)
float64 track_age_median   # median track age of the inliers
int32 rejoined_tracks      # inliers that continued a track the reference keyframe had lost
                           # (window/rejoin_tracks_px)

# Counts per pipeline step
int32 corners_left       # FAST corners kept in the left image
int32 corners_right      # FAST corners kept in the right image
int32 stereo_matches     # right -> left matches on the same row
int32 temporal_matches   # reference left -> current left matches
int32 circular_matches   # matches whose circle over the four images closed
int32 bucketed_matches   # matches left after bucketing
int32 inliers            # RANSAC inliers of the final motion

# Wall time per step [ms]
float64 detect_ms        # FAST + grid, both images
float64 describe_ms      # MSD descriptors, both images
float64 match_ms         # kd-tree, stereo / temporal / circular matching, bucketing, refinement
float64 estimate_ms      # triangulation, RANSAC, Gauss-Newton, covariance
float64 window_ms        # sliding window: track bookkeeping, local bundle adjustment, its covariance (0 with
                         # window_size 1)
float64 total_ms         # the whole core pipeline for this frame
float64 wrapper_ms       # the ROS wrapper's own work: message conversion, tf, publishing
float64 latency_ms       # ROS time at publishing minus the image stamp (includes transport and queueing)
