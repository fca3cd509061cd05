// SPDX-License-Identifier: GPL-3.0-or-later
#include "coseg/errors.hpp"

#include <filesystem>
#include <new>

namespace coseg {

ExitCode exitCodeFor(const std::exception& e) {
  if (dynamic_cast<const IoError*>(&e) || dynamic_cast<const std::filesystem::filesystem_error*>(&e))
    return ExitCode::Io;
  if (dynamic_cast<const std::bad_alloc*>(&e) || dynamic_cast<const InsufficientMemory*>(&e))
    return ExitCode::OutOfMemory;
  if (dynamic_cast<const SolverError*>(&e)) return ExitCode::Solver;
  if (dynamic_cast<const Cancelled*>(&e)) return ExitCode::Interrupted;
  return ExitCode::BadInput;
}

void throwIfCancelled(const CancelFlag* cancel) {
  if (cancel && cancel->load(std::memory_order_relaxed)) throw Cancelled();
}

}  // namespace coseg
