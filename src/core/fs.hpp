// File-system helpers: whole-file reads with clear errors, atomic writes (temp file + rename), and an
// advisory lock on a folder (a run folder in use by one process).
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>

namespace motionlab {

// The largest file a reader takes by default (docs/reliability.md, "Limits"); readers of bigger formats
// pass their own limit.
constexpr std::uint64_t kMaxReadBytes = std::uint64_t(1) << 30;  // 1 GiB

// Reads a whole regular file; InputError naming the path if it is missing, not a regular file (a folder,
// a FIFO, a device: refused without reading, so a FIFO never blocks), larger than `max_bytes` (checked
// against its size before reading) or unreadable.
std::string read_file(const std::filesystem::path& path, std::uint64_t max_bytes = kMaxReadBytes);

// Opens a regular file for reading (O_NONBLOCK, so a FIFO does not block the open; then fstat): its
// descriptor and size. InputError as read_file's.
struct OpenFile {
  int fd = -1;
  std::uint64_t size = 0;
};
OpenFile open_regular_file(const std::filesystem::path& path, std::uint64_t max_bytes = kMaxReadBytes);

// Refuses an output path that is a folder or anything but a regular file (a FIFO, a device): InputError
// naming `flag` and the path. Called before any work, so a bad --out writes nothing.
void check_output_file(const std::filesystem::path& path, const std::string& flag);

// Writes `bytes` to `path` atomically: a reader sees the old file or the new one, never a partial one.
void write_file_atomic(const std::filesystem::path& path, std::string_view bytes);

// Removes the temp files that write_file_atomic left in `dir` (not below it) when its process was killed
// between writing and renaming (".<name>.tmp<pid>_<n>"); the number removed. Only for a folder whose
// writers are known to be gone, e.g. one whose FolderLock the caller holds.
// With `dead_writers_only`, a temp file is removed only when its writer (the pid in its name, on this
// machine) is gone: for folders several processes may write at once (a sample cache). Also removes the
// temp names of earlier versions' cache writer ("<entry>.mlc.tmp-<pid>").
int remove_stale_temp_files(const std::filesystem::path& dir, bool dead_writers_only = false);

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
