// The run folder's files a stage writes: status.json, and train.jsonl appended a line an epoch (and cut
// back to the epoch a resumed stage starts from).
#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>

#include "core/error.hpp"
#include "core/fs.hpp"
#include "train/stage.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace motionlab::train {

void write_status(const fs::path& dir, const json& status) { write_file_atomic(dir / "status.json", status.dump(2) + "\n"); }

void append_line(const fs::path& p, const json& j) {
  // O_NOFOLLOW: a link planted at the log's name is not followed (docs/reliability.md, hostile input).
  const int fd = ::open(p.c_str(), O_WRONLY | O_APPEND | O_CREAT | O_NOFOLLOW | O_CLOEXEC, 0644);
  if (fd < 0) throw RuntimeFailure(p.string() + ": cannot open for writing (" + std::strerror(errno) + ")");
  const std::string line = j.dump() + "\n";
  std::size_t done = 0;
  while (done < line.size()) {
    const ssize_t n = ::write(fd, line.data() + done, line.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const std::string why = std::strerror(errno);
      ::close(fd);
      throw RuntimeFailure(p.string() + ": write failed (" + why + ")");
    }
    done += std::size_t(n);
  }
  if (::close(fd) != 0) throw RuntimeFailure(p.string() + ": write failed (" + std::strerror(errno) + ")");
}

void drop_lines_from(const fs::path& log, const std::string& stage, int start) {
  if (!fs::exists(log)) return;
  std::ifstream in(log);
  std::string kept, line;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    try {
      const json j = json::parse(line);
      if (j.value("stage", "") == stage && j.value("epoch", 0) >= start) continue;
    } catch (const json::exception&) {
      continue;  // a line cut by the kill
    }
    kept += line + "\n";
  }
  write_file_atomic(log, kept);
}

}  // namespace motionlab::train
