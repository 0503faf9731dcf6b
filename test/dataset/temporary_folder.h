#ifndef MSD_VO_TEST_DATASET_TEMPORARY_FOLDER_H
#define MSD_VO_TEST_DATASET_TEMPORARY_FOLDER_H

#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <string>

namespace msd_vo
{
namespace test
{

/// A fresh folder under the system's temporary folder, removed with everything in it at scope exit.
class TemporaryFolder
{
public:
  TemporaryFolder()
  {
    static std::atomic<int> counter{ 0 };
    path_ = (std::filesystem::temp_directory_path() /
             ("msd_vo_dataset_test_" + std::to_string(::getpid()) + "_" + std::to_string(counter++)))
                .string();
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }

  ~TemporaryFolder()
  {
    std::error_code ignored;
    std::filesystem::remove_all(path_, ignored);
  }

  TemporaryFolder(const TemporaryFolder&) = delete;
  TemporaryFolder& operator=(const TemporaryFolder&) = delete;

  const std::string& path() const
  {
    return path_;
  }

  /// Path of @p name inside the folder.
  std::string operator/(const std::string& name) const
  {
    return (std::filesystem::path(path_) / name).string();
  }

  /// Writes a text file (creating its folder) and returns its path.
  std::string write(const std::string& name, const std::string& contents) const
  {
    const std::filesystem::path file = std::filesystem::path(path_) / name;
    std::filesystem::create_directories(file.parent_path());
    std::ofstream(file, std::ios::binary) << contents;
    return file.string();
  }

  /// Number of entries (files and folders, hidden ones too) directly in @p sub.
  std::size_t entries(const std::string& sub = "") const
  {
    std::size_t count = 0;
    for (const auto& entry : std::filesystem::directory_iterator(std::filesystem::path(path_) / sub))
    {
      (void)entry;
      ++count;
    }
    return count;
  }

private:
  std::string path_;
};

}  // namespace test
}  // namespace msd_vo

#endif  // MSD_VO_TEST_DATASET_TEMPORARY_FOLDER_H
