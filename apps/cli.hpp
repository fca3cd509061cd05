// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// What the coseg tool's subcommands share: the global options, progress,
// interrupts, flag validators, the method's flags, and failure reporting.
#include <CLI/CLI.hpp>
#include <chrono>
#include <exception>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "coseg/errors.hpp"
#include "coseg/mesh.hpp"
#include "coseg/pipeline.hpp"

namespace coseg::cli {

/// What the global --quiet and --verbose ask for.
struct Chatter {
  bool quiet = false, verbose = false;
};

/// The global options, which apply to every subcommand.
struct Globals {
  int threads = 0;  ///< worker threads (0: all cores)
  Chatter chatter;
};

/// The global options: they may come before or after the subcommand.
void addGlobalOptions(CLI::App& app, Globals& globals);

/// Progress on stderr: on a terminal one updating line per stage (a bar,
/// items done of all, seconds since the start), plain lines otherwise.
class Progress {
 public:
  explicit Progress(bool quiet);
  void operator()(const std::string& stage, int done, int total);

 private:
  bool quiet_, tty_;
  std::chrono::steady_clock::time_point start_;
  std::mutex mutex_;
  std::string last_;
};

/// Set by SIGINT and SIGTERM while a subcommand works (catchInterrupts);
/// the library reads it between steps (CancelFlag, pipeline.hpp).
extern CancelFlag gCancel;

/// From here on SIGINT and SIGTERM set gCancel; a second signal ends the
/// process at once.
void catchInterrupts();

/// The run's options as coseg.json records them, with the thread count.
nlohmann::json optionsJson(const RunOptions& o, int threads);

/// --seed: a plain non-negative decimal integer that fits 64 bits. CLI11
/// alone would wrap "-1" and an overflowing value to 2^64-1 (and read a
/// leading 0 as octal), so the text is checked and rewritten in canonical
/// decimal before CLI11 converts it.
CLI::Validator seedText();

/// A finite floating-point value in [lo, hi]: CLI::Range lets nan through.
CLI::Validator finiteIn(double lo, double hi, const std::string& description);

/// The method's flags (--preset, --seed, --iterations, ..., --cache) onto `o`.
void addMethodOptions(CLI::App* cmd, RunOptions& o);

/// Applies a -k value ("N", "auto", "auto:LO-HI"; with `coarser`, also
/// "3,6", whose coarser levels go there); a bad one is refused as a usage
/// error naming the flag.
void setClusters(RunOptions& o, const std::string& text, const std::string& flag, std::vector<int>* coarser = nullptr);

/// -k/--clusters: a number of parts, or auto / auto:LO-HI; `given` keeps
/// the text as given.
void addClustersOption(CLI::App* cmd, RunOptions& o, std::vector<int>& coarser, std::string& given);

/// One warning line per mesh with defects that loading kept or repaired
/// (docs/mesh.md, "Defects"), quiet or not.
void warnOfDefects(const std::vector<Mesh>& meshes);

/// A descriptor cache that cannot be written is left out, with a warning,
/// before the heavy work.
void checkCacheFolder(std::string& cache);

/// A JSON Lines file rewritten whole (atomically) after each line, so a
/// reader never sees a half-written line. It is created empty first (an
/// unwritable path fails at once), and removed again if the run fails
/// before its first line (`abandon`). An empty path writes nothing.
class JsonLinesFile {
 public:
  explicit JsonLinesFile(std::string path);
  void add(const std::string& line);
  void abandon();

 private:
  std::string path_, lines_;
};

/// One line on stderr for what stopped a subcommand, and its exit code.
int reportFailure(const std::exception_ptr& failure);

}  // namespace coseg::cli
