// SPDX-License-Identifier: GPL-3.0-or-later
// The exit-code table of errors.hpp: each kind of failure has its own code,
// and a kind the table does not name counts as bad input.
#include <gtest/gtest.h>

#include <filesystem>
#include <new>
#include <system_error>

#include "coseg/errors.hpp"

using namespace coseg;

TEST(Errors, EachKindOfFailureHasItsExitCode) {
  EXPECT_EQ(exitCodeFor(InvalidInput("a.off: no faces")), ExitCode::BadInput);
  EXPECT_EQ(exitCodeFor(IoError("a.off: no such file")), ExitCode::Io);
  EXPECT_EQ(exitCodeFor(std::filesystem::filesystem_error("cannot list", std::make_error_code(std::errc::permission_denied))),
            ExitCode::Io);
  EXPECT_EQ(exitCodeFor(std::bad_alloc()), ExitCode::OutOfMemory);
  EXPECT_EQ(exitCodeFor(SolverError("eigensolver failed")), ExitCode::Solver);
  EXPECT_EQ(exitCodeFor(Cancelled()), ExitCode::Interrupted);
  EXPECT_EQ(exitCodeFor(std::runtime_error("anything else")), ExitCode::BadInput);
  EXPECT_EQ(static_cast<int>(ExitCode::Usage), 2);
  EXPECT_EQ(static_cast<int>(ExitCode::Interrupted), 128 + 2);  // the shell's code for SIGINT
  EXPECT_STREQ(Cancelled().what(), "interrupted");
}
