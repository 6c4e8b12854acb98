// Scratch files of the test executables: one folder per test program and process, so parallel runs never collide.
#pragma once

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

namespace imurt::test {

/// `name` in the folder `<temp>/<folder>_<pid>`, created if missing.
inline std::string temp_path(const std::string& folder, const std::string& name) {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / (folder + "_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  return (dir / name).string();
}

/// Replaces the file's contents with `text`, byte for byte.
inline void write_text(const std::string& path, const std::string& text) {
  std::ofstream(path, std::ios::binary | std::ios::trunc) << text;
}

}  // namespace imurt::test
