#ifndef MSD_VO_DATASET_ATOMIC_FILE_H
#define MSD_VO_DATASET_ATOMIC_FILE_H

#include <fstream>
#include <functional>
#include <ostream>
#include <string>

namespace msd_vo
{

/**
 * @brief A text or binary file that appears under its final name complete, or not at all.
 *
 * Everything is written to a hidden temporary file in the same folder as the
 * final path; commit() closes it and renames it over the final path (rename is
 * atomic on POSIX file systems, so a reader sees the old file or the new one).
 * When commit() is not reached (an exception, an early return) the destructor
 * removes the temporary file. This guards against a failing or interrupted
 * program, not against a power cut (nothing is fsync'ed).
 *
 * @code
 * AtomicFile file("out/poses.txt");
 * file.stream() << ...;
 * file.commit();
 * @endcode
 */
class AtomicFile
{
public:
  /**
   * @brief Creates the temporary file next to @p path.
   * @param path final path of the file; its folder must exist
   * @throws std::runtime_error naming the folder when the temporary file cannot be created
   */
  explicit AtomicFile(const std::string& path);

  /// @brief Removes the temporary file unless commit() succeeded.
  ~AtomicFile();

  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  /// @brief The stream to write the contents to (opened in binary mode).
  std::ostream& stream();

  /**
   * @brief Flushes, closes and renames the temporary file to the final path.
   * @throws std::runtime_error naming the file when a write failed (e.g. disk full) or the rename failed;
   *         the temporary file is removed then
   */
  void commit();

  /// @brief The final path given to the constructor.
  const std::string& path() const
  {
    return path_;
  }

  /// @brief The temporary file written until commit().
  const std::string& temporaryPath() const
  {
    return temporary_path_;
  }

private:
  std::string path_;
  std::string temporary_path_;
  std::ofstream stream_;
  bool committed_ = false;
};

/**
 * @brief Writes a file through a writer that wants a path (e.g. cv::imwrite), atomically.
 *
 * @p write is called with a temporary path in the same folder that keeps the
 * extension of @p path (cv::imwrite picks the format from it); when it returns
 * true the temporary file is renamed to @p path, otherwise (false or an
 * exception) it is removed and nothing appears under @p path.
 * @param path final path; its folder must exist
 * @param write writes the whole file to the path it is given; returns false (or throws) on failure
 * @throws std::runtime_error naming @p path on any failure (exceptions from @p write are passed on)
 */
void writeFileAtomically(const std::string& path, const std::function<bool(const std::string& temporary_path)>& write);

}  // namespace msd_vo

#endif  // MSD_VO_DATASET_ATOMIC_FILE_H
