#include "msd_vo/dataset/camera_info_file.h"

#include "msd_vo/dataset/atomic_file.h"
#include "msd_vo/dataset/number_text.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <sstream>
#include <stdexcept>

namespace msd_vo
{
namespace
{

// 13 significant digits: what calib.txt holds (appendScientific(..., 12)), so that P reads back
// the same from either file.
constexpr int kDigitsAfterPoint = 12;

std::string numberText(double value)
{
  std::string text;
  appendScientific(text, value, kDigitsAfterPoint);
  return text;
}

void writeMatrix(std::ostream& out, const char* name, int rows, int cols, const double* data, std::size_t count)
{
  out << name << ":\n  rows: " << rows << "\n  cols: " << cols << "\n  data: [";
  for (std::size_t i = 0; i < count; ++i)
  {
    out << (i == 0 ? "" : ", ") << numberText(data[i]);
  }
  out << "]\n";
}

/// Reads the fields of one file, each error naming the file and the field.
class FieldReader
{
public:
  FieldReader(const YAML::Node& root, std::string path) : root_(root), path_(std::move(path))
  {
  }

  YAML::Node field(const char* name) const
  {
    const YAML::Node node = root_[name];
    if (!node)
    {
      fail(name, "is missing");
    }
    return node;
  }

  std::string text(const char* name) const
  {
    const YAML::Node node = field(name);
    if (!node.IsScalar())
    {
      fail(name, "must be a text");
    }
    return node.Scalar();
  }

  int positive(const char* name) const
  {
    const YAML::Node node = field(name);
    double value = 0.0;
    if (!node.IsScalar() || !number(node.Scalar(), value) || value != std::floor(value) || value < 1.0 ||
        value > 1e6)
    {
      fail(name, "must be a positive whole number of pixels, got '" + YAML::Dump(node) + "'");
    }
    return static_cast<int>(value);
  }

  /// A matrix {rows, cols, data}; rows and cols must be those given, unless cols is 0 (any).
  std::vector<double> matrix(const char* name, int rows, int cols) const
  {
    const YAML::Node node = field(name);
    if (!node.IsMap())
    {
      fail(name, "must be a map of rows, cols and data");
    }
    const auto dimension = [&](const char* key) {
      const YAML::Node n = node[key];
      double value = -1.0;
      if (!n || !n.IsScalar() || !number(n.Scalar(), value) || value != std::floor(value) || value < 0.0)
      {
        fail(name, std::string("has no valid '") + key + "'");
      }
      return static_cast<int>(value);
    };
    const int file_rows = dimension("rows");
    const int file_cols = dimension("cols");
    if (file_rows != rows || (cols > 0 && file_cols != cols))
    {
      std::ostringstream why;
      why << "must be " << rows << " x " << (cols > 0 ? std::to_string(cols) : std::string("N")) << ", got "
          << file_rows << " x " << file_cols;
      fail(name, why.str());
    }
    const YAML::Node data = node["data"];
    if (!data || !data.IsSequence())
    {
      fail(name, "has no data list");
    }
    if (data.size() != static_cast<std::size_t>(file_rows) * static_cast<std::size_t>(file_cols))
    {
      std::ostringstream why;
      why << "holds " << data.size() << " values, but rows x cols = " << file_rows * file_cols;
      fail(name, why.str());
    }
    std::vector<double> values;
    for (std::size_t i = 0; i < data.size(); ++i)
    {
      double value = 0.0;
      if (!data[i].IsScalar() || !number(data[i].Scalar(), value) || !std::isfinite(value))
      {
        fail(name, "value " + std::to_string(i) + " is not a finite number: '" + YAML::Dump(data[i]) + "'");
      }
      values.push_back(value);
    }
    return values;
  }

  [[noreturn]] void fail(const std::string& field, const std::string& problem) const
  {
    throw std::runtime_error("camera calibration " + path_ + ": " + field + " " + problem);
  }

private:
  static bool number(const std::string& text, double& value)
  {
    return parseDouble(text.data(), text.data() + text.size(), value);
  }

  const YAML::Node& root_;
  std::string path_;
};

}  // namespace

void writeCameraInfoFile(const std::string& path, const CameraInfoCalibration& calibration)
{
  AtomicFile file(path);
  std::ostream& out = file.stream();
  out << "image_width: " << calibration.width << "\n"
      << "image_height: " << calibration.height << "\n"
      << "camera_name: " << calibration.camera_name << "\n";
  writeMatrix(out, "camera_matrix", 3, 3, calibration.K.data(), calibration.K.size());
  out << "distortion_model: " << calibration.distortion_model << "\n";
  writeMatrix(out, "distortion_coefficients", 1, static_cast<int>(calibration.D.size()), calibration.D.data(),
              calibration.D.size());
  writeMatrix(out, "rectification_matrix", 3, 3, calibration.R.data(), calibration.R.size());
  writeMatrix(out, "projection_matrix", 3, 4, calibration.P.data(), calibration.P.size());
  file.commit();
}

CameraInfoCalibration readCameraInfoFile(const std::string& path)
{
  // yaml-cpp leaks when handed a folder (see yaml_config.cpp): refuse it first.
  std::error_code error;
  if (std::filesystem::is_directory(path, error))
  {
    throw std::runtime_error("cannot read camera calibration " + path + ": it is a folder");
  }
  YAML::Node root;
  try
  {
    root = YAML::LoadFile(path);
  }
  catch (const YAML::BadFile&)
  {
    throw std::runtime_error("cannot read camera calibration " + path);
  }
  catch (const YAML::ParserException& e)
  {
    throw std::runtime_error("camera calibration " + path + " is not valid YAML: " + e.what());
  }
  catch (const std::exception& e)
  {
    throw std::runtime_error("cannot read camera calibration " + path + ": " + e.what());
  }
  if (!root.IsMap())
  {
    throw std::runtime_error("camera calibration " + path + ": expected a map of the camera_info fields");
  }
  const FieldReader reader(root, path);
  CameraInfoCalibration calibration;
  calibration.width = reader.positive("image_width");
  calibration.height = reader.positive("image_height");
  calibration.camera_name = root["camera_name"] ? reader.text("camera_name") : std::string();
  const std::vector<double> K = reader.matrix("camera_matrix", 3, 3);
  std::copy(K.begin(), K.end(), calibration.K.begin());
  calibration.distortion_model = reader.text("distortion_model");
  calibration.D = reader.matrix("distortion_coefficients", 1, 0);
  const std::size_t needed = calibration.distortion_model == "plumb_bob"             ? 5
                             : calibration.distortion_model == "rational_polynomial" ? 8
                                                                                     : calibration.D.size();
  if (!calibration.D.empty() && calibration.D.size() != needed)
  {
    reader.fail("distortion_coefficients", "holds " + std::to_string(calibration.D.size()) +
                                               " values, but distortion_model " + calibration.distortion_model +
                                               " needs " + std::to_string(needed));
  }
  const std::vector<double> R = reader.matrix("rectification_matrix", 3, 3);
  std::copy(R.begin(), R.end(), calibration.R.begin());
  const std::vector<double> P = reader.matrix("projection_matrix", 3, 4);
  std::copy(P.begin(), P.end(), calibration.P.begin());
  return calibration;
}

}  // namespace msd_vo
