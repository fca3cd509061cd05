// coseg — unsupervised co-segmentation of 3D shape families.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
/// \file errors.hpp
/// The small exception hierarchy of the library. Every message names the file
/// or element concerned and what is wrong, on one line, so that the command
/// line tool can print it as is.
#include <atomic>
#include <stdexcept>
#include <string>

namespace coseg {

/// Base of every error thrown by coseg.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The caller passed something the method cannot work with (bad options,
/// mismatched sizes, a mesh with no faces, ...).
class InvalidInput : public Error {
 public:
  using Error::Error;
};

/// A file could not be read or written, or its contents are malformed.
class IoError : public Error {
 public:
  using Error::Error;
};

/// A numerical solver failed (factorization, eigensolver, EM).
class SolverError : public Error {
 public:
  using Error::Error;
};

/// The work would not fit into the memory available (the pipeline's
/// estimate, checked before the heavy work).
class InsufficientMemory : public Error {
 public:
  using Error::Error;
};

/// The caller's cancellation flag was set (Ctrl-C in the CLI or in Python):
/// the run stopped between two steps and returns nothing.
class Cancelled : public Error {
 public:
  Cancelled() : Error("interrupted") {}
};

/// Set (by a signal handler, say) to stop a run: the stages read it between
/// steps and then throw Cancelled. Null: the run cannot be stopped.
using CancelFlag = std::atomic<bool>;

/// \throw Cancelled when `cancel` is set.
void throwIfCancelled(const CancelFlag* cancel);

/// The exit status of the `coseg` tool for each kind of failure: one table
/// for every subcommand (docs/cli.md, "Exit codes").
enum class ExitCode : int {
  Ok = 0,
  BadInput = 1,       ///< InvalidInput, and any error not listed below
  Usage = 2,          ///< a flag or argument the command line does not take
  Io = 3,             ///< IoError, std::filesystem::filesystem_error
  OutOfMemory = 4,    ///< std::bad_alloc, InsufficientMemory
  Solver = 5,         ///< SolverError
  Interrupted = 130,  ///< Cancelled: 128 + SIGINT; the tool exits 143 (128 + SIGTERM) on SIGTERM
};

/// The exit code for an exception caught at the top of a program:
/// IoError and std::filesystem::filesystem_error -> Io, std::bad_alloc ->
/// OutOfMemory, SolverError -> Solver, Cancelled -> Interrupted, anything
/// else -> BadInput.
ExitCode exitCodeFor(const std::exception& e);

}  // namespace coseg
