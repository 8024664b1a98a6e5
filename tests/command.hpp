#pragma once
// Runs the bubbly executable of this build, as a user would, for tests of the command line.
#include <catch2/catch.hpp>
#include <sys/wait.h>

#include <cstdio>
#include <string>

namespace bubbly::test {

struct CommandResult {
  int code;            ///< exit code (-1: did not exit normally)
  std::string output;  ///< stdout and stderr together
};

inline CommandResult run_bubbly(const std::string& args) {
  const std::string cmd = std::string(BUBBLY_BINARY_DIR) + "/app/bubbly " + args + " 2>&1";
  FILE* pipe = popen(cmd.c_str(), "r");
  REQUIRE(pipe);
  std::string out;
  char buf[4096];
  while (std::fgets(buf, sizeof buf, pipe)) out += buf;
  const int status = pclose(pipe);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out};
}

}  // namespace bubbly::test
