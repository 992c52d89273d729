/// @file atomic_file.hpp
/// @brief Files written atomically (a temporary file beside the target, flushed to disk,
/// then renamed over it), the clean-up of temporaries a killed writer left, and the test
/// seam that hears of every write. Without Eigen or anything else heavy: every writer of the
/// library and the programs uses it.
#pragma once

#include <cerrno>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <functional>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

#include <fcntl.h>
#include <unistd.h>

namespace decpomdp::io {

/// @brief How far a file write has got when write_observer() hears of it.
enum class WriteStage : std::uint8_t {
  temporary_written,  ///< the temporary file is on disk, not yet renamed over the target
  completed,          ///< the target holds the new content (or the new row)
};

/// @brief A test seam: called at each stage of every file the library writes (atomic
/// writes, and each row of a run's CSV logs), with the file's path. Empty unless set; the
/// crash-safety tests set it to stop a forked process at a chosen write, as a kill would.
/// @return The observer, which may be assigned.
inline std::function<void(const std::filesystem::path&, WriteStage)>& write_observer() {
  static std::function<void(const std::filesystem::path&, WriteStage)> observer;
  return observer;
}

/// @brief Tells write_observer(), if one is set, of a stage of a write.
/// @param path The file written.
/// @param stage How far the write has got.
inline void notify_write(const std::filesystem::path& path, WriteStage stage) {
  if (write_observer()) write_observer()(path, stage);
}

/// @brief Whether a file name is one of write_file_atomically()'s temporary files
/// (`.NAME.tmp.PID`).
/// @param name A file name without folder.
/// @return true for such a name.
[[nodiscard]] inline bool is_temporary_name(const std::string& name) {
  const std::size_t tmp = name.rfind(".tmp.");
  return name.size() > 1 && name.front() == '.' && tmp != std::string::npos && tmp > 1 &&
         name.find_first_not_of("0123456789", tmp + 5) == std::string::npos && name.size() > tmp + 5;
}

/// @brief Deletes the temporary files that a process killed during write_file_atomically()
/// left in a folder (only one process writes a run folder, so none of them is live).
/// @param folder The folder (nothing happens if it does not exist).
inline void remove_temporary_files(const std::filesystem::path& folder) {
  std::error_code ec;
  if (!std::filesystem::is_directory(folder, ec)) return;
  std::vector<std::filesystem::path> stale;
  for (const auto& entry : std::filesystem::directory_iterator(folder, ec)) {
    if (entry.is_regular_file(ec) && is_temporary_name(entry.path().filename().string())) stale.push_back(entry.path());
  }
  for (const auto& p : stale) std::filesystem::remove(p, ec);
}

/// @brief Writes a file atomically: to a temporary file beside @p path, flushed to disk,
/// then renamed over @p path (and the folder flushed), so readers and crashes see either
/// the old content or the new, never a mix.
/// @param path The target file; its folder must exist.
/// @param data The content.
/// @throws std::runtime_error with the system's reason if any step fails (the target is
/// then unchanged and the temporary file removed).
inline void write_file_atomically(const std::filesystem::path& path, std::span<const std::byte> data) {
  const std::filesystem::path folder = path.has_parent_path() ? path.parent_path() : std::filesystem::path(".");
  std::string temp_name(1, '.');
  temp_name += path.filename().string();
  temp_name += ".tmp.";
  temp_name += std::to_string(::getpid());
  const std::filesystem::path temp = folder / temp_name;
  auto system_error = [&](const std::string& what) {
    const int code = errno;
    ::unlink(temp.c_str());
    throw std::runtime_error(path.string() + ": " + what + ": " + std::strerror(code));
  };
  const int fd = ::open(temp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) system_error("cannot create " + temp.string());
  std::size_t written = 0;
  while (written < data.size()) {
    const ssize_t n = ::write(fd, data.data() + written, data.size() - written);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      ::close(fd);
      system_error("cannot write");
    }
    written += static_cast<std::size_t>(n);
  }
  if (::fsync(fd) != 0) {
    ::close(fd);
    system_error("cannot flush to disk");
  }
  if (::close(fd) != 0) system_error("cannot close");
  notify_write(path, WriteStage::temporary_written);
  if (::rename(temp.c_str(), path.c_str()) != 0) system_error("cannot rename the temporary file into place");
  const int dir = ::open(folder.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dir >= 0) {
    ::fsync(dir);  // makes the rename durable; failure here cannot lose the file
    ::close(dir);
  }
  notify_write(path, WriteStage::completed);
}

/// @brief Writes a text file atomically (see write_file_atomically()).
/// @param path The target file; its folder must exist.
/// @param text The content.
/// @throws std::runtime_error with the system's reason if any step fails.
inline void write_text_atomically(const std::filesystem::path& path, std::string_view text) {
  write_file_atomically(path, std::as_bytes(std::span<const char>(text.data(), text.size())));
}

}  // namespace decpomdp::io
