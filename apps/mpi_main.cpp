// SPDX-License-Identifier: GPL-3.0-or-later
// coseg-mpi: `coseg run`, `apply` and `bench` with the shapes spread over
// MPI ranks (docs/mpi.md): `mpirun -np N coseg-mpi run ...`. Every rank
// parses the same line and runs the same subcommand; the shapes' work is
// shared out by the spread (spread.hpp), and rank 0 alone prints and
// writes. The other subcommands are refused with one line.
#include <tbb/global_control.h>
#include <tbb/info.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <array>
#include <chrono>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>

#include "cli.hpp"
#include "commands.hpp"
#include "coseg/errors.hpp"
#include "mpi/mpi_spread.hpp"

using namespace coseg::cli;

namespace {

/// The subcommand of coseg that coseg-mpi does not run, if the line names one.
std::string refusedSubcommand(int argc, char** argv) {
  static const std::array<std::string, 5> kOthers = {"demo", "eval", "describe", "render", "label"};
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "run" || a == "apply" || a == "bench") return "";
    for (const std::string& o : kOthers)
      if (a == o) return o;
  }
  return "";
}

/// A rank other than 0 prints nothing: its output would repeat rank 0's.
/// Returns where a failure of the rank's own goes: its stderr as it was.
FILE* silenceOtherRanks(int rank) {
  if (rank == 0) return stderr;
  const int copy = dup(fileno(stderr));
  FILE* kept = copy >= 0 ? fdopen(copy, "w") : nullptr;
  // A rank that cannot silence itself prints twice; it runs on.
  (void)std::freopen("/dev/null", "w", stdout);
  (void)std::freopen("/dev/null", "w", stderr);
  return kept ? kept : stderr;
}

/// The output folder must be on a filesystem every rank shares (the
/// checkpoint beside it too): rank 0 leaves a mark beside it, and every
/// rank must see it. \throw IoError naming the folder otherwise.
void checkSharedFolder(const coseg::mpi::MpiSpread& spread, const std::string& out) {
  namespace fs = std::filesystem;
  if (spread.ranks() == 1) return;
  fs::path folder = fs::absolute(fs::path(out)).lexically_normal();
  if (!folder.has_filename()) folder = folder.parent_path();
  const fs::path mark = folder.parent_path() / (".coseg-mpi-shared-" + std::to_string(::getpid()));
  std::string name = mark.string();
  // Every rank looks for rank 0's mark, by rank 0's name of it.
  int size = static_cast<int>(name.size());
  MPI_Bcast(&size, 1, MPI_INT, 0, MPI_COMM_WORLD);
  name.resize(static_cast<size_t>(size));
  MPI_Bcast(name.data(), size, MPI_CHAR, 0, MPI_COMM_WORLD);
  std::error_code ec;
  int wrote = 0;
  if (spread.rank() == 0) wrote = static_cast<bool>(std::ofstream(name).put('\n'));
  // A folder rank 0 cannot write to is refused by the run's own check.
  MPI_Bcast(&wrote, 1, MPI_INT, 0, MPI_COMM_WORLD);
  if (!wrote) return;
  int seen = fs::exists(name, ec) ? 1 : 0, all = 0;
  MPI_Allreduce(&seen, &all, 1, MPI_INT, MPI_MIN, MPI_COMM_WORLD);
  MPI_Barrier(MPI_COMM_WORLD);
  if (spread.rank() == 0) fs::remove(name, ec);
  if (!all)
    throw coseg::IoError(out + ": not on a filesystem every rank shares (a rank cannot see what rank 0 writes beside "
                               "it); give an output folder that all ranks reach");
}

int parseAndRun(int argc, char** argv, const coseg::mpi::MpiSpread& spread) {
  const int rank = spread.rank();
  CLI::App app{"coseg-mpi: coseg run, apply and bench with the shapes spread over MPI ranks (mpirun -np N coseg-mpi ...)"};
  app.require_subcommand(1);
  Globals globals;
  addGlobalOptions(app, globals);
  RunArgs runArgs;
  CLI::App* run = addRunCommand(app, runArgs);
  ApplyArgs applyArgs;
  CLI::App* apply = addApplyCommand(app, applyArgs);
  BenchArgs benchArgs;
  CLI::App* bench = addBenchCommand(app, benchArgs);
  std::string rankStats;
  app.add_option("--rank-stats", rankStats,
                 "after a run, write every rank's peak memory and what its shares moved, by topic, as JSON to this "
                 "file (docs/mpi.md)");
  app.footer("Example:\n  mpirun -np 4 coseg-mpi run family/ -k 3 -o out/\n\n"
             "The other subcommands of coseg (demo, eval, describe, render, label) are not run under MPI.");
  app.failure_message([](const CLI::App*, const CLI::Error& e) {
    return std::string("coseg-mpi: ") + e.what() + " (coseg-mpi --help)\n";
  });
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : static_cast<int>(coseg::ExitCode::Usage);
  }
  // Rank 0 writes the JSON Lines alone.
  if (rank != 0) benchArgs.json.clear();
  tbb::global_control threadLimit(tbb::global_control::max_allowed_parallelism,
                                  globals.threads > 0 ? globals.threads : tbb::info::default_concurrency());
  if (*run) checkSharedFolder(spread, runArgs.out);
  if (*apply) checkSharedFolder(spread, applyArgs.out);
  int code = 0;
  if (*run) code = runRun(runArgs, globals);
  if (*apply) code = runApply(applyArgs, globals);
  if (*bench) code = runBench(benchArgs, globals);
  if (code == 0 && !rankStats.empty()) {
    const std::string json = coseg::mpi::rankStatsJson(spread);
    if (rank == 0) {
      std::ofstream out(rankStats);
      if (!(out << json)) throw coseg::IoError(rankStats + ": cannot write the rank statistics");
    }
  }
  return code;
}

}  // namespace

int main(int argc, char** argv) {
  if (const std::string other = refusedSubcommand(argc, argv); !other.empty()) {
    std::fprintf(stderr, "coseg-mpi: '%s' is not run under MPI (coseg-mpi runs run, apply and bench): use coseg %s\n",
                 other.c_str(), other.c_str());
    return static_cast<int>(coseg::ExitCode::Usage);
  }
  int provided = 0;
  MPI_Init_thread(&argc, &argv, MPI_THREAD_FUNNELED, &provided);
  const coseg::mpi::MpiSpread spread;
  coseg::installShapeSpread(&spread);
  FILE* failures = silenceOtherRanks(spread.rank());
  int code = 0;
  try {
    code = parseAndRun(argc, argv, spread);
  } catch (...) {
    if (spread.rank() != 0) {
      // Rank 0 reports a failure that every rank meets (bad input is read
      // by all) and ends the job; a rank that fails alone reports its own.
      std::this_thread::sleep_for(std::chrono::seconds(2));
      std::ostringstream line;
      std::streambuf* was = std::cerr.rdbuf(line.rdbuf());
      code = reportFailure(std::current_exception());
      std::cerr.rdbuf(was);
      std::fprintf(failures, "coseg-mpi: rank %d: %s", spread.rank(), line.str().c_str());
      std::fflush(failures);
    } else {
      code = reportFailure(std::current_exception());
    }
    if (spread.ranks() > 1) MPI_Abort(MPI_COMM_WORLD, code);
  }
  coseg::installShapeSpread(nullptr);
  MPI_Finalize();
  return code;
}
