// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Running the coseg tool from a test: its exit status, stdout and stderr.
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace coseg::testing {

struct CliResult {
  int status;
  std::string out, err;
};

inline std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

inline void writeText(const std::filesystem::path& p, const std::string& s) {
  std::ofstream(p, std::ios::binary) << s;
}

/// Runs `coseg <args>` with stdout and stderr captured in files of `dir`.
inline CliResult runCoseg(const std::string& args, const std::filesystem::path& dir) {
  const std::string cmd = std::string(COSEG_BINARY_DIR) + "/coseg " + args + " >" + (dir / "stdout").string() +
                          " 2>" + (dir / "stderr").string();
  const int rc = std::system(cmd.c_str());
  return {WIFEXITED(rc) ? WEXITSTATUS(rc) : -1, slurp(dir / "stdout"), slurp(dir / "stderr")};
}

/// Lines in `s` (newlines).
inline int lineCount(const std::string& s) {
  int n = 0;
  for (char c : s) n += c == '\n';
  return n;
}

}  // namespace coseg::testing
