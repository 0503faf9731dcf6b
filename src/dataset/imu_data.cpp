#include "msd_vo/dataset/imu_data.h"

#include "msd_vo/dataset/atomic_file.h"
#include "msd_vo/dataset/number_text.h"
#include "msd_vo/dataset/pose_file.h"
#include "msd_vo/dataset/synthetic_world.h"

#include <Eigen/SVD>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace msd_vo
{
namespace
{

namespace fs = std::filesystem;

constexpr double kPi = 3.14159265358979323846;

bool isBlank(const std::string& line)
{
  return line.find_first_not_of(" \t") == std::string::npos;
}

std::string where(const std::string& path, std::size_t line)
{
  return path + ":" + std::to_string(line);
}

bool isLeapYear(long year)
{
  return (year % 4 == 0 && year % 100 != 0) || year % 400 == 0;
}

/// Days from 1970-01-01 to the given date (proleptic Gregorian calendar, year >= 1970).
long daysSinceEpoch(long year, int month, int day)
{
  static const int kMonthDays[12] = { 31, 28, 31, 30, 31, 30, 31, 31, 30, 31, 30, 31 };
  long days = 0;
  for (long y = 1970; y < year; ++y)
    days += isLeapYear(y) ? 366 : 365;
  for (int m = 1; m < month; ++m)
    days += kMonthDays[m - 1] + ((m == 2 && isLeapYear(year)) ? 1 : 0);
  return days + day - 1;
}

/// Reads a fixed number of decimal digits starting at @p text[at]; false when they are not digits.
bool digits(const std::string& text, std::size_t at, std::size_t count, long& value)
{
  if (at + count > text.size())
    return false;
  value = 0;
  for (std::size_t i = at; i < at + count; ++i)
  {
    if (text[i] < '0' || text[i] > '9')
      return false;
    value = value * 10 + (text[i] - '0');
  }
  return true;
}

/// "YYYY-MM-DD HH:MM:SS[.fffffffff]" (KITTI raw timestamps) as nanoseconds since 1970 (UTC or not: only differences are used).
bool parseKittiTimestamp(std::string text, long long& nanoseconds)
{
  while (!text.empty() && (text.back() == ' ' || text.back() == '\t'))
    text.pop_back();
  long year = 0, month = 0, day = 0, hour = 0, minute = 0, second = 0;
  if (text.size() < 19 || text[4] != '-' || text[7] != '-' || text[10] != ' ' || text[13] != ':' || text[16] != ':' ||
      !digits(text, 0, 4, year) || !digits(text, 5, 2, month) || !digits(text, 8, 2, day) ||
      !digits(text, 11, 2, hour) || !digits(text, 14, 2, minute) || !digits(text, 17, 2, second))
    return false;
  if (year < 1970 || month < 1 || month > 12 || day < 1 || day > 31 || hour > 23 || minute > 59 || second > 60)
    return false;
  long fraction = 0;
  if (text.size() > 19)
  {
    const std::size_t count = text.size() - 20;
    if (text[19] != '.' || count == 0 || count > 9 || !digits(text, 20, count, fraction))
      return false;
    for (std::size_t i = count; i < 9; ++i)
      fraction *= 10;
  }
  const long long seconds = static_cast<long long>(daysSinceEpoch(year, static_cast<int>(month), static_cast<int>(day))) *
                                86400LL +
                            hour * 3600LL + minute * 60LL + second;
  nanoseconds = seconds * 1000000000LL + fraction;
  return true;
}

std::vector<long long> readKittiTimestamps(const std::string& path)
{
  const std::vector<std::string> lines = readTextLines(path);
  std::vector<long long> stamps;
  for (std::size_t i = 0; i < lines.size(); ++i)
  {
    if (isBlank(lines[i]))
      continue;
    long long ns = 0;
    if (!parseKittiTimestamp(lines[i], ns))
      throw std::runtime_error(where(path, i + 1) + ": '" + lines[i] +
                               "' is not a KITTI timestamp (YYYY-MM-DD HH:MM:SS.fffffffff)");
    stamps.push_back(ns);
  }
  if (stamps.empty())
    throw std::runtime_error("'" + path + "' holds no timestamps");
  return stamps;
}

/// A standard normal number from two uniform ones (Box-Muller): std::normal_distribution differs
/// between standard libraries, this does not.
double gaussian(SeededRandom& random)
{
  const double u1 = 1.0 - random.uniform(0.0, 1.0);  // (0, 1]
  const double u2 = random.uniform(0.0, 1.0);
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * kPi * u2);
}

Eigen::Vector3d gaussian3(SeededRandom& random)
{
  const double x = gaussian(random);
  const double y = gaussian(random);
  const double z = gaussian(random);
  return Eigen::Vector3d(x, y, z);
}

}  // namespace

Eigen::Vector3d MotionState::specificForce() const
{
  return T_world_body.linear().transpose() * (acceleration + Eigen::Vector3d(0.0, 0.0, kSyntheticGravity));
}

Eigen::Matrix3d bodyFromCamera()
{
  // Columns: the camera's x (right), y (down) and z (forward) axes in the body frame (x forward, y left, z up).
  Eigen::Matrix3d m;
  m << 0.0, 0.0, 1.0, -1.0, 0.0, 0.0, 0.0, -1.0, 0.0;
  return m;
}

std::vector<ImuSample> readImuFile(const std::string& path)
{
  const std::vector<std::string> lines = readTextLines(path);
  std::vector<ImuSample> samples;
  for (std::size_t i = 0; i < lines.size(); ++i)
  {
    const std::string& line = lines[i];
    const std::size_t start = line.find_first_not_of(" \t");
    if (start == std::string::npos || line[start] == '#')
      continue;
    const std::vector<double> v = parseNumbers(line, where(path, i + 1));
    if (v.size() != 4 && v.size() != 7)
      throw std::runtime_error(where(path, i + 1) + ": " + std::to_string(v.size()) +
                               " numbers, expected 7 (t wx wy wz ax ay az) or 4 (t wx wy wz)");
    ImuSample s;
    s.stamp = v[0];
    s.gyro = Eigen::Vector3d(v[1], v[2], v[3]);
    s.accel = v.size() == 7 ? Eigen::Vector3d(v[4], v[5], v[6])
                            : Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
    samples.push_back(s);
  }
  if (samples.empty())
    throw std::runtime_error("'" + path + "' holds no IMU samples");
  return samples;
}

void writeImuFile(const std::string& path, const std::vector<ImuSample>& samples, const std::string& frame_note)
{
  std::string text =
      "# IMU samples, one a line: t wx wy wz ax ay az\n"
      "#   t         time [s] on the clock of times.txt (frame i at times.txt line i)\n"
      "#   wx wy wz  angular rate [rad/s] in the IMU frame\n"
      "#   ax ay az  specific force (what an accelerometer reads: acceleration minus gravity) [m/s^2],\n"
      "#             IMU frame; at rest and level it reads +9.81 m/s^2 on the up axis\n"
      "# " +
      frame_note + "\n";
  for (const ImuSample& s : samples)
  {
    appendScientific(text, s.stamp, 9);
    for (int k = 0; k < 3; ++k)
    {
      text += ' ';
      appendScientific(text, s.gyro[k], 9);
    }
    for (int k = 0; k < 3; ++k)
    {
      text += ' ';
      appendScientific(text, s.accel[k], 9);
    }
    text += '\n';
  }
  AtomicFile file(path);
  file.stream() << text;
  file.commit();
}

std::vector<ImuSample> readKittiOxts(const std::string& oxts_folder)
{
  const fs::path folder(oxts_folder);
  std::error_code error;
  if (!fs::is_directory(folder, error))
    throw std::runtime_error("'" + oxts_folder + "' is not a folder (expected a KITTI raw oxts/ folder)");
  const std::string stamps_path = (folder / "timestamps.txt").string();
  std::string images_path = (folder / "image_00_timestamps.txt").string();
  if (!fs::exists(images_path, error))
    images_path = (folder.parent_path() / "image_00" / "timestamps.txt").string();
  if (!fs::exists(images_path, error))
    throw std::runtime_error("no left image timestamps for '" + oxts_folder +
                             "': expected image_00_timestamps.txt in it or ../image_00/timestamps.txt");
  const std::vector<long long> packet_ns = readKittiTimestamps(stamps_path);
  const long long zero = readKittiTimestamps(images_path).front();
  std::vector<ImuSample> samples;
  samples.reserve(packet_ns.size());
  for (std::size_t i = 0; i < packet_ns.size(); ++i)
  {
    char name[32];
    std::snprintf(name, sizeof(name), "%010zu.txt", i);
    const std::string path = (folder / "data" / name).string();
    const std::vector<std::string> lines = readTextLines(path);
    std::size_t line = 0;
    while (line < lines.size() && isBlank(lines[line]))
      ++line;
    if (line == lines.size())
      throw std::runtime_error("'" + path + "' is empty");
    const std::vector<double> v = parseNumbers(lines[line], where(path, line + 1));
    if (v.size() < 23)
      throw std::runtime_error(where(path, line + 1) + ": " + std::to_string(v.size()) +
                               " numbers, an OXTS packet has 30 (see dataformat.txt)");
    ImuSample s;
    s.stamp = static_cast<double>(packet_ns[i] - zero) * 1e-9;
    s.accel = Eigen::Vector3d(v[11], v[12], v[13]);
    s.gyro = Eigen::Vector3d(v[17], v[18], v[19]);
    samples.push_back(s);
  }
  return samples;
}

std::optional<Eigen::Isometry3d> readImuToCamera(const std::string& calib_path)
{
  const std::vector<std::string> lines = readTextLines(calib_path);
  const std::string key = "Tr_imu_to_cam0:";
  for (std::size_t i = 0; i < lines.size(); ++i)
  {
    if (lines[i].compare(0, key.size(), key) != 0)
      continue;
    const std::vector<double> v = parseNumbers(lines[i].substr(key.size()), where(calib_path, i + 1));
    Eigen::Matrix<double, 3, 4> m;
    bool finite = v.size() == 12;
    for (std::size_t k = 0; finite && k < 12; ++k)
    {
      finite = std::isfinite(v[k]);
      m(static_cast<int>(k / 4), static_cast<int>(k % 4)) = v[k];
    }
    if (!finite)
      throw std::runtime_error(where(calib_path, i + 1) + ": Tr_imu_to_cam0 needs 12 finite numbers (3x4 row-major)");
    // Calibration files round to ~7 digits: the nearest rotation (polar decomposition).
    const Eigen::JacobiSVD<Eigen::Matrix3d> svd(m.leftCols<3>(), Eigen::ComputeFullU | Eigen::ComputeFullV);
    Eigen::Matrix3d rotation = svd.matrixU() * svd.matrixV().transpose();
    if (rotation.determinant() < 0.0 || (rotation - m.leftCols<3>()).cwiseAbs().maxCoeff() > 1e-3)
      throw std::runtime_error(where(calib_path, i + 1) + ": the rotation of Tr_imu_to_cam0 is not a rotation matrix");
    Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
    t.linear() = rotation;
    t.translation() = m.col(3);
    return t;
  }
  return std::nullopt;
}

std::string imuToCameraLine(const Eigen::Isometry3d& camera_from_imu)
{
  std::string line = "Tr_imu_to_cam0:";
  for (int r = 0; r < 3; ++r)
  {
    for (int c = 0; c < 4; ++c)
    {
      line += ' ';
      appendScientific(line, camera_from_imu.matrix()(r, c), 12);
    }
  }
  return line + "\n";
}

std::string SyntheticImuParams::validate() const
{
  std::ostringstream why;
  const double values[] = { gyro_noise_density,  gyro_bias_random_walk,  gyro_bias_sigma,
                            accel_noise_density, accel_bias_random_walk, accel_bias_sigma };
  bool noise_ok = true;
  for (double v : values)
    noise_ok = noise_ok && std::isfinite(v) && v >= 0.0 && v <= 100.0;
  if (!(rate >= 10.0 && rate <= 2000.0))
    why << "IMU rate must be in 10..2000 Hz (got " << rate << ")";
  else if (!noise_ok)
    why << "IMU noise densities, bias random walks and biases must be in 0..100";
  else if (!(time_offset >= -1.0 && time_offset <= 1.0))
    why << "IMU time offset must be in -1..1 s (got " << time_offset << ")";
  return why.str();
}

std::vector<ImuSample> synthesizeImu(const SyntheticMotion& motion, double duration, const SyntheticImuParams& params,
                                     std::uint32_t seed)
{
  const std::string why = params.validate();
  if (!why.empty())
    throw std::invalid_argument("synthetic IMU: " + why);
  SeededRandom random(seed);
  const double dt = 1.0 / params.rate;
  // Discrete white noise of a density n [unit/sqrt(Hz)] sampled at rate r: sigma = n * sqrt(r);
  // a random walk of density w over one step: w * sqrt(dt).
  const double gyro_sigma = params.gyro_noise_density * std::sqrt(params.rate);
  const double accel_sigma = params.accel_noise_density * std::sqrt(params.rate);
  const double gyro_walk = params.gyro_bias_random_walk * std::sqrt(dt);
  const double accel_walk = params.accel_bias_random_walk * std::sqrt(dt);
  Eigen::Vector3d gyro_bias = params.gyro_bias_sigma * gaussian3(random);
  Eigen::Vector3d accel_bias = params.accel_bias_sigma * gaussian3(random);
  const long count = static_cast<long>(std::floor(duration * params.rate + 1e-9)) + 1;
  std::vector<ImuSample> samples;
  samples.reserve(static_cast<std::size_t>(std::max(0L, count)));
  for (long j = 0; j < count; ++j)
  {
    const double t = static_cast<double>(j) / params.rate;
    const MotionState state = motion.stateAt(t);
    ImuSample s;
    s.stamp = t - params.time_offset;
    s.gyro = state.angular_velocity + gyro_bias + gyro_sigma * gaussian3(random);
    s.accel = state.specificForce() + accel_bias + accel_sigma * gaussian3(random);
    samples.push_back(s);
    gyro_bias += gyro_walk * gaussian3(random);
    accel_bias += accel_walk * gaussian3(random);
  }
  return samples;
}

}  // namespace msd_vo
