#include "msd_vo/dataset/atomic_file.h"

#include <fcntl.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <stdexcept>
#include <system_error>

namespace msd_vo
{
namespace
{

std::string errnoText(int error)
{
  return std::error_code(error, std::generic_category()).message();
}

/**
 * Reserves a fresh hidden file next to @p path, keeping its extension so that
 * writers choosing the format from the name still work. Neither the standard
 * library nor Boost.Filesystem creates a unique file with a chosen suffix and
 * the usual permissions (mkstemps gives mode 0600), hence open(O_EXCL) in a loop.
 */
std::string reserveTemporaryPath(const std::string& path)
{
  static std::atomic<unsigned> counter{ 0 };
  const std::filesystem::path final_path(path);
  if (final_path.filename().empty())
  {
    throw std::runtime_error("cannot write '" + path + "': the path names a folder, not a file");
  }
  const std::filesystem::path folder = final_path.parent_path();
  const std::string stem = final_path.stem().string();
  const std::string extension = final_path.extension().string();
  for (int attempt = 0; attempt < 100; ++attempt)
  {
    const std::string name = "." + stem + ".tmp-" + std::to_string(::getpid()) + "-" +
                             std::to_string(counter.fetch_add(1)) + extension;
    const std::string candidate = (folder / name).string();
    const int fd = ::open(candidate.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
    if (fd >= 0)
    {
      ::close(fd);
      return candidate;
    }
    if (errno != EEXIST)
    {
      const std::string folder_text = folder.empty() ? std::string(".") : folder.string();
      throw std::runtime_error("cannot write '" + path + "': cannot create a temporary file in folder '" +
                               folder_text + "' (" + errnoText(errno) +
                               "); check that the folder exists and is writable");
    }
  }
  throw std::runtime_error("cannot write '" + path + "': no free temporary file name next to it");
}

void renameOver(const std::string& temporary_path, const std::string& path)
{
  if (std::rename(temporary_path.c_str(), path.c_str()) != 0)
  {
    const int error = errno;
    std::remove(temporary_path.c_str());
    throw std::runtime_error("cannot write '" + path + "': renaming the temporary file failed (" +
                             errnoText(error) + ")");
  }
}

}  // namespace

AtomicFile::AtomicFile(const std::string& path) : path_(path), temporary_path_(reserveTemporaryPath(path))
{
  stream_.open(temporary_path_, std::ios::out | std::ios::binary | std::ios::trunc);
  if (!stream_)
  {
    std::remove(temporary_path_.c_str());
    throw std::runtime_error("cannot write '" + path_ + "': cannot open temporary file '" + temporary_path_ + "'");
  }
}

AtomicFile::~AtomicFile()
{
  if (!committed_)
  {
    stream_.close();
    std::remove(temporary_path_.c_str());
  }
}

std::ostream& AtomicFile::stream()
{
  return stream_;
}

void AtomicFile::commit()
{
  if (committed_)
  {
    throw std::runtime_error("cannot write '" + path_ + "': commit() called twice");
  }
  stream_.flush();
  const bool written = static_cast<bool>(stream_);
  stream_.close();
  if (!written || stream_.fail())
  {
    std::remove(temporary_path_.c_str());
    committed_ = true;  // nothing left to clean up
    throw std::runtime_error("cannot write '" + path_ + "': writing failed (disk full or file system error?)");
  }
  committed_ = true;
  renameOver(temporary_path_, path_);
}

void writeFileAtomically(const std::string& path, const std::function<bool(const std::string& temporary_path)>& write)
{
  const std::string temporary_path = reserveTemporaryPath(path);
  bool ok = false;
  try
  {
    ok = write(temporary_path);
  }
  catch (...)
  {
    std::remove(temporary_path.c_str());
    throw;
  }
  if (!ok)
  {
    std::remove(temporary_path.c_str());
    throw std::runtime_error("cannot write '" + path + "': the writer failed (unsupported format, or disk full?)");
  }
  renameOver(temporary_path, path);
}

}  // namespace msd_vo
