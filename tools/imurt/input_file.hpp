// Input files of the CLI commands: a missing or unreadable file is reported before anything else, naming the file
// and the reason (errno text), instead of surfacing later as "cannot tell the format" or "no samples".
#pragma once

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <string>

#include "imurt/core/expected.hpp"

namespace imurt::cli {

/// Succeeds when `path` can be opened for reading and is not a directory; otherwise fails with "PATH: cannot open:
/// REASON" or "PATH: cannot read: Is a directory" (code: the errno). `what` (e.g. "--gyro") prefixes the message when
/// given.
[[nodiscard]] inline Status check_input_file(const std::string& path, const std::string& what = {}) {
  const std::string name = (what.empty() ? std::string() : what + " ") + (path.empty() ? "''" : path);
  // O_NONBLOCK: a FIFO without a writer must not hang the check (regular files ignore it).
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK);
  if (fd < 0) {
    const int e = errno;
    return fail(name + ": cannot open: " + std::strerror(e), e);
  }
  struct stat st {};
  const bool is_dir = ::fstat(fd, &st) == 0 && S_ISDIR(st.st_mode);
  ::close(fd);
  if (is_dir) return fail(name + ": cannot read: " + std::strerror(EISDIR), EISDIR);
  return {};
}

}  // namespace imurt::cli
