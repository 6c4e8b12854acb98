// Input files of the CLI commands: a missing or unreadable file is reported before anything else, naming the file
// and the reason (errno text), instead of surfacing later as "cannot tell the format" or "no samples".
#pragma once

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <string>

namespace imurt::cli {

/// Empty when `path` can be opened for reading and is not a directory; otherwise "PATH: cannot open: REASON" or
/// "PATH: cannot read: Is a directory". `what` (e.g. "--gyro") prefixes the message when given.
inline std::string input_file_problem(const std::string& path, const std::string& what = {}) {
  const std::string name = (what.empty() ? std::string() : what + " ") + (path.empty() ? "''" : path);
  // O_NONBLOCK: a FIFO without a writer must not hang the check (regular files ignore it).
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK);
  if (fd < 0) return name + ": cannot open: " + std::strerror(errno);
  struct stat st {};
  const bool is_dir = ::fstat(fd, &st) == 0 && S_ISDIR(st.st_mode);
  ::close(fd);
  if (is_dir) return name + ": cannot read: " + std::strerror(EISDIR);
  return {};
}

}  // namespace imurt::cli
