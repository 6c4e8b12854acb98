// Runs the imurt executable (IMURT_CLI) as a child process and collects its exit code and output. Header-only.
#pragma once

#include <sys/wait.h>

#include <cstdio>
#include <string>
#include <vector>

#ifndef IMURT_CLI
#error "cli_run.hpp needs IMURT_CLI, the path of the imurt executable"
#endif

namespace imurt::test {

struct CliRun {
  int exit_code = -1;
  std::string output;  // stdout and stderr
};

/// Arguments are test-made paths and flags (no single quotes), each quoted for the shell.
inline CliRun run_cli(const std::vector<std::string>& args) {
  std::string cmd = IMURT_CLI;
  for (const auto& a : args) cmd += " '" + a + "'";
  cmd += " 2>&1 </dev/null";
  CliRun r;
  FILE* p = ::popen(cmd.c_str(), "r");
  if (p == nullptr) return r;
  char buf[4096];
  std::size_t n = 0;
  while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) r.output.append(buf, n);
  const int status = ::pclose(p);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + (WIFSIGNALED(status) ? WTERMSIG(status) : 0);
  return r;
}

}  // namespace imurt::test
