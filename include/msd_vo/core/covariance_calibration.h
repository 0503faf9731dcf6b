#ifndef MSD_VO_CORE_COVARIANCE_CALIBRATION_H
#define MSD_VO_CORE_COVARIANCE_CALIBRATION_H

#include <cmath>

namespace msd_vo
{

/// Residual standard deviation at which the calibration factor equals its scale [px].
constexpr double kCalibrationResidualPx = 0.2;

/**
 * @brief The factor that turns a least-squares covariance s^2 (J^T W J)^-1 into the reported one:
 *        scale * (s / kCalibrationResidualPx)^exponent.
 *
 * The normal equations take every image coordinate's error as independent. The errors they leave
 * out (the calibration, the rectification, lens distortion, the refinement's patch anchoring) are
 * shared by many matches and do not average out, and they grow with how badly the images fit the
 * model: on KITTI (s about 0.21 px) the mean NEES of the motions is about 22 times the 6 of a
 * consistent covariance when uncalibrated, on clean synthetic images (s about 0.13 px) 3-6 times.
 * A factor that grows with s covers both; exponent 0 is a constant factor.
 * @param residual_variance_px2 s^2, the residual variance of one image coordinate [px^2], > 0
 */
inline double covarianceCalibration(double residual_variance_px2, double scale, double exponent)
{
  return scale *
         std::pow(residual_variance_px2 / (kCalibrationResidualPx * kCalibrationResidualPx), 0.5 * exponent);
}

}  // namespace msd_vo

#endif  // MSD_VO_CORE_COVARIANCE_CALIBRATION_H
