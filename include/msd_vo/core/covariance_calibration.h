#ifndef MSD_VO_CORE_COVARIANCE_CALIBRATION_H
#define MSD_VO_CORE_COVARIANCE_CALIBRATION_H

#include <algorithm>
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

/**
 * @brief The factor of the inverse normal matrix in a calibrated covariance: c * s^2, with
 *        s^2 = max(@p squared_error / @p dof, @p floor_px^2) and c = covarianceCalibration(s^2, ...).
 * @param squared_error sum of the squared residuals [px^2]; @param dof residuals minus unknowns, > 0
 */
inline double calibratedResidualVariance(double squared_error, double dof, double floor_px, double scale,
                                         double exponent)
{
  const double variance = std::max(squared_error / dof, floor_px * floor_px);
  return covarianceCalibration(variance, scale, exponent) * variance;
}

}  // namespace msd_vo

#endif  // MSD_VO_CORE_COVARIANCE_CALIBRATION_H
