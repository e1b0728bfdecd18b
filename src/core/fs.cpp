#include "core/fs.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <random>
#include <sstream>

#include "core/error.hpp"

namespace fs = std::filesystem;

namespace motionlab {

namespace {

std::string size_text(std::uint64_t b) {
  char buf[64];
  if (b >= (std::uint64_t(1) << 30)) std::snprintf(buf, sizeof buf, "%.1f GiB", double(b) / double(1ull << 30));
  else if (b >= (std::uint64_t(1) << 20)) std::snprintf(buf, sizeof buf, "%.1f MiB", double(b) / double(1ull << 20));
  else std::snprintf(buf, sizeof buf, "%llu bytes", (unsigned long long)b);
  return buf;
}

const char* kind_of(mode_t m) {
  if (S_ISDIR(m)) return "a directory";
  if (S_ISFIFO(m)) return "a FIFO";
  if (S_ISCHR(m)) return "a character device";
  if (S_ISBLK(m)) return "a block device";
  if (S_ISSOCK(m)) return "a socket";
  return "not a regular file";
}

}  // namespace

OpenFile open_regular_file(const fs::path& path, std::uint64_t max_bytes) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_NOCTTY | O_CLOEXEC);
  if (fd < 0) {
    const int err = errno;
    if (err == ENOENT) throw InputError(path.string() + ": no such file");
    if (err == EISDIR) throw InputError(path.string() + ": is a directory, expected a file");
    throw InputError(path.string() + ": cannot open: " + std::strerror(err));
  }
  struct stat st {};
  if (::fstat(fd, &st) != 0) {
    const int err = errno;
    ::close(fd);
    throw InputError(path.string() + ": cannot stat: " + std::strerror(err));
  }
  if (!S_ISREG(st.st_mode)) {
    ::close(fd);
    if (S_ISDIR(st.st_mode)) throw InputError(path.string() + ": is a directory, expected a file");
    throw InputError(path.string() + ": is " + kind_of(st.st_mode) + ", expected a regular file");
  }
  if (std::uint64_t(st.st_size) > max_bytes) {
    ::close(fd);
    throw InputError(path.string() + ": " + size_text(std::uint64_t(st.st_size)) + ", larger than the " +
                     size_text(max_bytes) + " this reader accepts");
  }
  // Back to blocking reads (O_NONBLOCK only kept the open from waiting).
  const int flags = ::fcntl(fd, F_GETFL);
  if (flags >= 0) ::fcntl(fd, F_SETFL, flags & ~O_NONBLOCK);
  return {fd, std::uint64_t(st.st_size)};
}

std::string read_file(const fs::path& path, std::uint64_t max_bytes) {
  const OpenFile f = open_regular_file(path, max_bytes);
  std::string out;
  try {
    out.resize(std::size_t(f.size));
  } catch (const std::bad_alloc&) {
    ::close(f.fd);
    throw RuntimeFailure(path.string() + ": out of memory reading " + size_text(f.size));
  }
  // Read to the end, not just the size fstat gave: files of /proc say 0, a file may grow meanwhile; never past
  // max_bytes.
  std::size_t done = 0;
  for (;;) {
    if (done == out.size()) {
      if (std::uint64_t(out.size()) > max_bytes) {
        ::close(f.fd);
        throw InputError(path.string() + ": larger than the " + size_text(max_bytes) + " this reader accepts");
      }
      out.resize(std::size_t(std::min<std::uint64_t>(std::max<std::uint64_t>(out.size() * 2, 4096), max_bytes + 1)));
    }
    const ssize_t n = ::read(f.fd, out.data() + done, out.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) {
      const int err = errno;
      ::close(f.fd);
      throw InputError(path.string() + ": read error: " + std::strerror(err));
    }
    if (n == 0) break;
    done += std::size_t(n);
  }
  ::close(f.fd);
  out.resize(done);
  return out;
}

void check_output_file(const fs::path& path, const std::string& flag) {
  if (path.empty()) throw InputError(flag + ": empty path");
  struct stat st {};
  if (::stat(path.c_str(), &st) == 0) {
    if (S_ISDIR(st.st_mode)) throw InputError(flag + ": " + path.string() + " is a directory, expected a file name");
    if (!S_ISREG(st.st_mode)) throw InputError(flag + ": " + path.string() + " is " + kind_of(st.st_mode) + ", expected a file name");
  }
}

void write_file_atomic(const fs::path& path, std::string_view bytes) {
  const fs::path dir = path.has_parent_path() ? path.parent_path() : fs::path(".");
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw RuntimeFailure(dir.string() + ": cannot create directory: " + ec.message());
  std::random_device rd;
  const fs::path tmp = dir / ("." + path.filename().string() + ".tmp" + std::to_string(::getpid()) + "_" +
                              std::to_string(rd()));
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0644);
  if (fd < 0) throw RuntimeFailure(path.string() + ": cannot write: " + std::strerror(errno));
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      const std::string why = std::strerror(errno);
      ::close(fd);
      ::unlink(tmp.c_str());
      throw RuntimeFailure(path.string() + ": write failed: " + why);
    }
    done += std::size_t(n);
  }
  if (::fsync(fd) != 0 || ::close(fd) != 0) {
    const std::string why = std::strerror(errno);
    ::unlink(tmp.c_str());
    throw RuntimeFailure(path.string() + ": write failed: " + why);
  }
  if (::rename(tmp.c_str(), path.c_str()) != 0) {
    const std::string why = std::strerror(errno);
    ::unlink(tmp.c_str());
    throw RuntimeFailure(path.string() + ": cannot rename into place: " + why);
  }
}

int remove_stale_temp_files(const fs::path& dir, bool dead_writers_only) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return 0;
  auto digits = [](const std::string& s) { return !s.empty() && s.find_first_not_of("0123456789") == std::string::npos; };
  auto gone = [](const std::string& pid) {
    const long p = std::atol(pid.c_str());
    return p > 0 && ::kill(pid_t(p), 0) != 0 && errno == ESRCH;
  };
  int removed = 0;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    const std::string n = e.path().filename().string();
    std::string pid;
    if (const auto t = n.rfind(".mlc.tmp-"); t != std::string::npos && t > 0 && digits(n.substr(t + 9))) {
      pid = n.substr(t + 9);  // "<entry>.mlc.tmp-<pid>": the temp name of earlier versions' cache writer
    } else {
      const auto t2 = n.rfind(".tmp"), u = n.rfind('_');
      if (n.size() < 2 || n[0] != '.' || t2 == std::string::npos || t2 == 0 || u == std::string::npos || u < t2) continue;
      if (!digits(n.substr(t2 + 4, u - t2 - 4)) || !digits(n.substr(u + 1))) continue;
      pid = n.substr(t2 + 4, u - t2 - 4);
    }
    if (!e.is_regular_file(ec) || e.is_symlink(ec)) continue;
    if (dead_writers_only && !gone(pid)) continue;
    if (fs::remove(e.path(), ec)) ++removed;
  }
  return removed;
}

std::optional<FolderLock> FolderLock::try_acquire(const std::filesystem::path& folder, long* holder,
                                                  const std::string& name) {
  if (holder) *holder = 0;
  if (!std::filesystem::is_directory(folder)) throw InputError(folder.string() + ": no such folder to lock");
  const std::string file = (folder / name).string();
  const int fd = ::open(file.c_str(), O_RDWR | O_CREAT | O_NOFOLLOW | O_CLOEXEC, 0644);
  if (fd < 0) throw RuntimeFailure(file + ": cannot open: " + std::strerror(errno));
  if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
    const int err = errno;
    if (holder) {
      char buf[32] = {0};
      if (::pread(fd, buf, sizeof buf - 1, 0) > 0) *holder = std::atol(buf);
    }
    ::close(fd);
    if (err == EWOULDBLOCK) return std::nullopt;
    throw RuntimeFailure(file + ": cannot lock: " + std::strerror(err));
  }
  const std::string pid = std::to_string(long(::getpid())) + "\n";
  // The pid is only for messages; the lock holds without it.
  if (::ftruncate(fd, 0) == 0) (void)!::pwrite(fd, pid.data(), pid.size(), 0);
  return FolderLock(fd);
}

FolderLock& FolderLock::operator=(FolderLock&& o) noexcept {
  if (this != &o) {
    if (fd_ >= 0) ::close(fd_);
    fd_ = o.fd_;
    o.fd_ = -1;
  }
  return *this;
}

FolderLock::~FolderLock() {
  if (fd_ >= 0) ::close(fd_);  // closing the last descriptor releases the flock
}

}  // namespace motionlab
