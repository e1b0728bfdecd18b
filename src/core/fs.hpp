// File-system helpers: whole-file reads with clear errors, atomic writes (temp file + rename), and an
// advisory lock on a folder (a run folder in use by one process).
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <string_view>

namespace motionlab {

// Reads a whole regular file; InputError naming the path if it is missing, a directory or unreadable.
std::string read_file(const std::filesystem::path& path);

// Writes `bytes` to `path` atomically: a reader sees the old file or the new one, never a partial one.
void write_file_atomic(const std::filesystem::path& path, std::string_view bytes);

// Removes the temp files that write_file_atomic left in `dir` (not below it) when its process was killed
// between writing and renaming (".<name>.tmp<pid>_<n>"); the number removed. Only for a folder whose
// writers are known to be gone, e.g. one whose FolderLock the caller holds.
int remove_stale_temp_files(const std::filesystem::path& dir);

// An exclusive flock(2) on FOLDER/.lock (or another file name), held while the object lives (the kernel drops it when the process
// dies, so a killed process never leaves a stale lock). The file records the holder's pid.
class FolderLock {
 public:
  // The lock, or nullopt when another open file (this or another process) holds it; `holder` then gets
  // the pid recorded in the file (0 if unknown). InputError if the folder does not exist.
  // `name` is the lock file's name inside the folder.
  static std::optional<FolderLock> try_acquire(const std::filesystem::path& folder, long* holder = nullptr,
                                               const std::string& name = ".lock");
  FolderLock(FolderLock&& o) noexcept : fd_(o.fd_) { o.fd_ = -1; }
  FolderLock& operator=(FolderLock&& o) noexcept;
  FolderLock(const FolderLock&) = delete;
  FolderLock& operator=(const FolderLock&) = delete;
  ~FolderLock();

 private:
  explicit FolderLock(int fd) : fd_(fd) {}
  int fd_ = -1;
};

}  // namespace motionlab
