// Shared by the fuzz targets: readers that take a path get the input through one file per process (in /dev/shm
// when it exists, so an iteration costs no disk write).
#pragma once

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <string>

namespace imurt::fuzz {

/// Writes data to this process's input file (suffix names the format, e.g. ".csv") and returns its path.
inline std::string write_input(const std::uint8_t* data, std::size_t size, const char* suffix) {
  const char* dir = ::access("/dev/shm", W_OK) == 0 ? "/dev/shm" : "/tmp";
  const std::string path = std::string(dir) + "/imurt_fuzz_" + std::to_string(::getpid()) + suffix;
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (f == nullptr) __builtin_trap();  // the harness itself is broken: stop the run
  if (size > 0 && std::fwrite(data, 1, size, f) != size) __builtin_trap();
  if (std::fclose(f) != 0) __builtin_trap();
  return path;
}

}  // namespace imurt::fuzz
