// SPDX-License-Identifier: GPL-3.0-or-later
// The command-line tool as a user meets it: bad input gives one line on
// stderr naming the file, a non-zero exit, and no half-written output; the
// same inputs and seed give identical labels at 1 and 2 threads.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cstdlib>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include <nlohmann/json.hpp>

#include "common/cli_run.hpp"

// Built with AddressSanitizer (`make test-sanitize`): g++ defines the first, clang answers the second.
#if defined(__SANITIZE_ADDRESS__)
#define COSEG_TEST_UNDER_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define COSEG_TEST_UNDER_ASAN 1
#endif
#endif

#include "common/gltf_files.hpp"
#include "common/test_data.hpp"
#include "coseg/labels.hpp"
#include "coseg/mesh.hpp"

namespace fs = std::filesystem;

namespace {

using Result = coseg::testing::CliResult;
using coseg::testing::runCoseg;
using coseg::testing::slurp;
using coseg::testing::writeText;

// How many times `what` occurs in `s`.
int occurrences(const std::string& s, const std::string& what) {
  int n = 0;
  for (std::size_t at = s.find(what); at != std::string::npos; at = s.find(what, at + 1)) ++n;
  return n;
}

int lines(const std::string& s) { return coseg::testing::lineCount(s); }

}  // namespace

class Cli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir = coseg::testing::tempDir(std::string("cli_") + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    const Result r = runCoseg("-q demo -n 4 --seed 3 -o " + (dir / "family").string(), dir);
    ASSERT_EQ(r.status, 0) << r.err;
  }
  fs::path dir;
};

TEST_F(Cli, BrokenMeshAmongGoodOnesStopsBeforeAnyWork) {
  fs::copy(dir / "family", dir / "mixed");
  writeText(dir / "mixed" / "zz_broken.off", "OFF\n4 2 0\n0 0 0\n1 0 0\n");
  const Result r = runCoseg("-q run " + (dir / "mixed").string() + " -k 3 -o " + (dir / "out").string(), dir);
  EXPECT_NE(r.status, 0);
  EXPECT_EQ(lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("zz_broken.off"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("truncated"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "out")) << "no output may be written for bad input";
}

TEST_F(Cli, WhatTheMethodCannotDoIsSaidPlainly) {
  const std::string one = (dir / "family" / "goblet_00.off").string();
  Result r = runCoseg("-q run " + one + " -k 2 -o " + (dir / "out").string(), dir);
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.err.find("at least 2 shapes"), std::string::npos) << r.err;
  r = runCoseg("-q run " + (dir / "family").string() + " -k 40 --patches 5 -o " + (dir / "out").string(), dir);
  EXPECT_NE(r.status, 0);
  EXPECT_EQ(lines(r.err), 1) << r.err;
  r = runCoseg("-q run " + (dir / "nothing-here").string() + " -k 3", dir);
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.err.find("nothing-here"), std::string::npos) << r.err;
  writeText(dir / "mesh.xyz", "0 0 0\n");
  r = runCoseg("-q run " + (dir / "mesh.xyz").string() + " " + one + " -k 3", dir);
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.err.find("unknown mesh extension"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "out"));
}

TEST_F(Cli, RunWritesEveryOutputAndEvalScoresIt) {
  const Result r = runCoseg("-q run " + (dir / "family").string() + " -k 3 -o " + (dir / "out").string() + " --gt " +
                             (dir / "family").string(),
                         dir);
  ASSERT_EQ(r.status, 0) << r.err;
  for (int i = 0; i < 4; ++i) {
    const std::string stem = "goblet_0" + std::to_string(i);
    EXPECT_TRUE(fs::exists(dir / "out" / (stem + ".seg"))) << stem;
    EXPECT_TRUE(fs::exists(dir / "out" / (stem + ".ply"))) << stem;
  }
  const std::string json = slurp(dir / "out" / "coseg.json");
  for (const char* key : {"\"options\"", "\"shapes\"", "\"iterations\"", "\"seconds\"", "\"peak_rss_mib\"", "\"label_area\"",
                          "\"active_clusters\"", "\"vanished_clusters\"", "\"cluster_share\""})
    EXPECT_NE(json.find(key), std::string::npos) << key;
  // The demo's three parts all survive: clusters_used is the number of
  // distinct labels of the written .seg files.
  std::set<int> used;
  for (int i = 0; i < 4; ++i) {
    std::ifstream seg(dir / "out" / ("goblet_0" + std::to_string(i) + ".seg"));
    for (int l; seg >> l;) used.insert(l);
  }
  ASSERT_FALSE(used.empty());
  EXPECT_GE(*used.begin(), 0);
  EXPECT_LT(*used.rbegin(), 3);
  EXPECT_NE(json.find("\"clusters_used\": " + std::to_string(used.size())), std::string::npos) << json.substr(0, 600);
  const Result e = runCoseg("eval --gt " + (dir / "family").string() + " --pred " + (dir / "out").string() + " --json", dir);
  ASSERT_EQ(e.status, 0) << e.err;
  const std::string last = e.out.substr(e.out.rfind('{'));
  EXPECT_NE(last.find("\"accuracy\""), std::string::npos);
  EXPECT_NE(last.find("\"rand_index_error\""), std::string::npos);
}

TEST_F(Cli, BenchMergesPartsByALabelingScheme) {
  // The demo family's parts, from its first label file (name line, then faces).
  std::vector<std::string> parts;
  {
    std::ifstream in(dir / "family" / "goblet_00_labels.txt");
    std::string name, faces;
    while (std::getline(in, name) && std::getline(in, faces)) parts.push_back(name);
  }
  ASSERT_GE(parts.size(), 3u);
  writeText(dir / "scheme.csv", "category,part,merged_into\nfamily," + parts[0] + "," + parts[1] + "\n");
  Result r = runCoseg("-q bench " + dir.string() + " --categories family --label-scheme " + (dir / "scheme.csv").string() +
                          " --json " + (dir / "bench.jsonl").string(),
                      dir);
  ASSERT_EQ(r.status, 0) << r.err;
  const std::string json = slurp(dir / "bench.jsonl");
  EXPECT_NE(json.find("\"clusters\":" + std::to_string(parts.size() - 1) + ",\"clusters_used\":"), std::string::npos) << json;
  // A part the category does not have, and a broken scheme: one line naming the file.
  writeText(dir / "typo.csv", "category,part,merged_into\nfamily,no_such_part," + parts[1] + "\n");
  r = runCoseg("-q bench " + dir.string() + " --categories family --label-scheme " + (dir / "typo.csv").string(), dir);
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.err.find("typo.csv: category family has no part 'no_such_part'"), std::string::npos) << r.err;
  EXPECT_EQ(lines(r.err), 1) << r.err;
  writeText(dir / "nocat.csv", "category,part,merged_into\nfamly," + parts[0] + "," + parts[1] + "\n");
  r = runCoseg("-q bench " + dir.string() + " --categories family --label-scheme " + (dir / "nocat.csv").string(), dir);
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.err.find("nocat.csv: category famly is not a folder of"), std::string::npos) << r.err;
  writeText(dir / "broken.csv", "category,part\n");
  r = runCoseg("-q bench " + dir.string() + " --categories family --label-scheme " + (dir / "broken.csv").string(), dir);
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.err.find("broken.csv: line 1"), std::string::npos) << r.err;
  EXPECT_EQ(lines(r.err), 1) << r.err;
}

TEST_F(Cli, BenchObjectiveComparesTheTruthWithTheRunsLabels) {
  // --objective: the objective of the truth and of the run's labels, and a
  // run from the truth, per category; on the planted family the run from
  // the truth keeps it.
  Result r = runCoseg("-q bench " + dir.string() + " --categories family --iterations 2 --objective --json " +
                          (dir / "bench.jsonl").string(),
                      dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("objective: the truth is better on "), std::string::npos) << r.out;
  const nlohmann::json o = nlohmann::json::parse(slurp(dir / "bench.jsonl"))["objective"];
  ASSERT_TRUE(o.is_object()) << o.dump();
  for (const char* key : {"truth", "run", "from_truth", "from_truth_accuracy", "part_truth", "part_run", "faces", "seconds"})
    EXPECT_TRUE(o[key].is_number()) << key << " " << o.dump();
  EXPECT_GT(o["faces"].get<double>(), 0);
  EXPECT_EQ(o["truth_better"].get<bool>(), o["truth"].get<double>() < o["run"].get<double>());
  EXPECT_GE(o["from_truth_accuracy"].get<double>(), 0.9) << o.dump();
  // Without --objective the key is null; with --auto-k or --labeled, refused.
  r = runCoseg("-q bench " + dir.string() + " --categories family --iterations 1 --json " + (dir / "b2.jsonl").string(),
               dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(nlohmann::json::parse(slurp(dir / "b2.jsonl"))["objective"].is_null());
  for (const std::string extra : {" --auto-k auto", " --labeled 1"}) {
    r = runCoseg("-q bench " + dir.string() + " --categories family --objective" + extra, dir);
    EXPECT_NE(r.status, 0) << extra;
    EXPECT_NE(r.err.find("--objective"), std::string::npos) << r.err;
    EXPECT_EQ(lines(r.err), 1) << r.err;
  }
}

TEST_F(Cli, SplitMergeOptionIsRecordedAndChecked) {
  // --split-merge 0 --context 0 is the paper's iteration alone: at most
  // --iterations records; the options are written to coseg.json; a negative
  // count is refused.
  Result r = runCoseg("-q run " + (dir / "family").string() + " -k 3 --iterations 2 --split-merge 0 --context 0 -o " +
                          (dir / "out").string(),
                      dir);
  ASSERT_EQ(r.status, 0) << r.err;
  const std::string json = slurp(dir / "out" / "coseg.json");
  const nlohmann::json options = nlohmann::json::parse(json)["options"];
  EXPECT_EQ(options["refine"]["split_merge_candidates"], 0) << options.dump();
  EXPECT_EQ(options["refine"]["context_weight"], 0.0) << options.dump();
  EXPECT_EQ(options["iterations"], 2) << options.dump();
  const int records = occurrences(json, "\"changed_area\"");
  EXPECT_GE(records, 1);
  EXPECT_LE(records, 2);
  r = runCoseg("-q run " + (dir / "family").string() + " -k 3 --split-merge -1 -o " + (dir / "bad").string(), dir);
  EXPECT_NE(r.status, 0);
  EXPECT_FALSE(fs::exists(dir / "bad"));
  r = runCoseg("-q run " + (dir / "family").string() + " -k 3 --context -0.5 -o " + (dir / "bad").string(), dir);
  EXPECT_NE(r.status, 0);
  EXPECT_FALSE(fs::exists(dir / "bad"));
}

// --print-defaults prints every option of a run, with the flags given
// applied, and needs neither inputs nor -k; docs/cli.md shows the same JSON.
TEST_F(Cli, PrintDefaultsShowsEveryOptionAndTheDocsShowTheSame) {
  Result r = runCoseg("run --print-defaults --no-cache", dir);
  ASSERT_EQ(r.status, 0) << r.err;
  const nlohmann::json defaults = nlohmann::json::parse(r.out);
  EXPECT_EQ(defaults["refine"]["split_merge_candidates"], 2);
  EXPECT_EQ(defaults["refine"]["tightness_prior"], 7);
  EXPECT_EQ(defaults["restarts"], 3);
  EXPECT_EQ(defaults["descriptors"]["compute"], nlohmann::json::parse(R"(["sdf", "hks"])"));
  r = runCoseg("run --no-cache --split-merge 0 --smoothness 8 --print-defaults", dir);
  ASSERT_EQ(r.status, 0) << r.err;
  const nlohmann::json changed = nlohmann::json::parse(r.out);
  EXPECT_EQ(changed["refine"]["split_merge_candidates"], 0);
  EXPECT_EQ(changed["refine"]["smoothness"], 8.0);
  // The paper's method as written: its descriptors and weights, K = 3, the
  // iteration alone, one run; flags given override the preset wherever they stand.
  r = runCoseg("run --no-cache --smoothness 8 --preset paper --print-defaults", dir);
  ASSERT_EQ(r.status, 0) << r.err;
  const nlohmann::json paper = nlohmann::json::parse(r.out);
  EXPECT_EQ(paper["descriptors"]["compute"], nlohmann::json::parse(R"(["agd", "cf", "sdf", "sc"])"));
  EXPECT_EQ(paper["initial"]["weights"]["agd"], 0.7);
  EXPECT_EQ(paper["initial"]["scale_neighbor"], 0);
  EXPECT_EQ(paper["refine"]["weights"]["sc"], 0.7);
  EXPECT_EQ(paper["refine"]["gmm"]["components"], 3);
  EXPECT_EQ(paper["refine"]["split_merge_candidates"], 0);
  EXPECT_EQ(paper["refine"]["refill_share"], 0.0);
  EXPECT_EQ(paper["refine"]["context_weight"], 0.0);
  EXPECT_EQ(paper["refine"]["tightness_prior"], 0);
  EXPECT_EQ(paper["restarts"], 1);
  EXPECT_EQ(paper["refine"]["smoothness"], 8.0);
  r = runCoseg("run --preset nonsense --print-defaults", dir);
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.err.find("--preset"), std::string::npos) << r.err;
  // docs/cli.md's block under "## Effective defaults" is this output.
  const std::string doc = slurp(fs::path(COSEG_SOURCE_DIR) / "docs" / "cli.md");
  const size_t section = doc.find("## Effective defaults");
  ASSERT_NE(section, std::string::npos);
  const size_t open = doc.find("```json\n", section);
  ASSERT_NE(open, std::string::npos);
  const size_t close = doc.find("```", open + 8);
  EXPECT_EQ(nlohmann::json::parse(doc.substr(open + 8, close - open - 8)), defaults)
      << "docs/cli.md's effective defaults differ from coseg run --print-defaults --no-cache";
}

TEST_F(Cli, RestartsAreRecordedAndChecked) {
  // --restarts 2: two runs recorded in coseg.json with their crease scores
  // and the one kept; 0 restarts are refused before any output.
  Result r = runCoseg("-q run " + (dir / "family").string() + " -k 3 --iterations 1 --split-merge 0 --restarts 2 -o " +
                          (dir / "out").string(),
                      dir);
  ASSERT_EQ(r.status, 0) << r.err;
  const std::string json = slurp(dir / "out" / "coseg.json");
  EXPECT_NE(json.find("\"restarts\": 2"), std::string::npos) << json.substr(0, 400);
  EXPECT_EQ(occurrences(json, "\"crease\""), 2);
  EXPECT_NE(json.find("\"chosen_restart\""), std::string::npos);
  r = runCoseg("-q run " + (dir / "family").string() + " -k 3 --restarts 0 -o " + (dir / "bad").string(), dir);
  EXPECT_NE(r.status, 0);
  EXPECT_FALSE(fs::exists(dir / "bad"));
}

// -k auto: coseg.json records the k chosen and every candidate's score, the
// summary names it, and a range limits the candidates.
TEST_F(Cli, AutomaticKIsRecordedWithEveryCandidate) {
  const std::string family = (dir / "family").string();
  Result r = runCoseg("run " + family + " -k auto --iterations 1 --restarts 1 --no-cache -o " + (dir / "out").string(), dir);
  ASSERT_EQ(r.status, 0) << r.err;
  nlohmann::json j = nlohmann::json::parse(slurp(dir / "out" / "coseg.json"));
  const int k = j["clusters"].get<int>();
  EXPECT_EQ(j["cluster_count"]["clusters"].get<int>(), k);
  EXPECT_EQ(j["options"]["clusters"].get<int>(), 0);
  const auto& candidates = j["cluster_count"]["candidates"];
  ASSERT_EQ(candidates.size(), 11u);  // the default range, 2-12
  for (std::size_t i = 0; i < candidates.size(); ++i) {
    EXPECT_EQ(candidates[i]["clusters"].get<int>(), static_cast<int>(i) + 2);
    EXPECT_TRUE(candidates[i]["score"].is_number());
  }
  EXPECT_EQ(j["shapes"][0]["label_area"].size(), static_cast<std::size_t>(k));
  EXPECT_NE(r.out.find("k = " + std::to_string(k) + " (chosen by "), std::string::npos) << r.out;
  r = runCoseg("-q run " + family + " -k auto:3-4 --iterations 0 --restarts 1 --no-cache -o " + (dir / "range").string(),
               dir);
  ASSERT_EQ(r.status, 0) << r.err;
  j = nlohmann::json::parse(slurp(dir / "range" / "coseg.json"));
  EXPECT_EQ(j["cluster_count"]["candidates"].size(), 2u);
  EXPECT_GE(j["clusters"].get<int>(), 3);
  EXPECT_LE(j["clusters"].get<int>(), 4);
  // With k given there is no choice to record.
  r = runCoseg("-q run " + family + " -k 3 --iterations 0 --restarts 1 --no-cache -o " + (dir / "given").string(), dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(nlohmann::json::parse(slurp(dir / "given" / "coseg.json"))["cluster_count"].is_null());
}

// Every numeric flag is checked as the command line is parsed: a bad value
// is refused with the usage exit code, one line on stderr naming the flag,
// and nothing written.
TEST_F(Cli, EveryNumericFlagIsCheckedAtParseTime) {
  const std::string family = (dir / "family").string();
  const fs::path bad = dir / "bad";
  const std::string runArgs = "run " + family + " -k 3 --no-cache -o " + bad.string() + " ";
  const std::string benchArgs = "bench " + dir.string() + " --categories family --no-cache --json " + bad.string() + " ";
  const std::string demoArgs = "demo -o " + bad.string() + " ";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {runArgs + "--smoothness nan", "--smoothness"},
      {runArgs + "--smoothness inf", "--smoothness"},
      {runArgs + "--smoothness -1", "--smoothness"},
      {runArgs + "--seed -1", "--seed"},
      {runArgs + "--seed 18446744073709551616", "--seed"},
      {runArgs + "--seed 1.5", "--seed"},
      {runArgs + "--seed 0x10", "--seed"},
      {runArgs + "--iterations nan", "--iterations"},
      {runArgs + "--iterations -1", "--iterations"},
      {runArgs + "--restarts inf", "--restarts"},
      {runArgs + "--patches nan", "--patches"},
      {runArgs + "--split-merge nan", "--split-merge"},
      {runArgs + "--context nan", "--context"},
      {runArgs + "--context inf", "--context"},
      {"run " + family + " -k nan -o " + bad.string(), "--clusters"},
      {"run " + family + " -k foo -o " + bad.string(), "-k"},
      {"run " + family + " -k 1 -o " + bad.string(), "-k"},
      {"run " + family + " -k auto:5-3 -o " + bad.string(), "-k"},
      {"run " + family + " -k auto:1-3 -o " + bad.string(), "-k"},
      {"run " + family + " -k auto:3-65 -o " + bad.string(), "-k"},
      {"run " + family + " -k auto: -o " + bad.string(), "-k"},
      {runArgs + "--auto-k-resamples 0", "--auto-k-resamples"},
      {runArgs + "--auto-k-keep 0", "--auto-k-keep"},
      {runArgs + "--auto-k-keep nan", "--auto-k-keep"},
      {runArgs + "--auto-k-criterion best", "--auto-k-criterion"},
      {benchArgs + "--auto-k foo", "--auto-k"},
      {benchArgs + "--auto-k 4", "--auto-k"},
      {benchArgs + "--auto-k auto:6-2", "--auto-k"},
      {"--threads nan " + runArgs, "--threads"},
      {"--threads -1 " + runArgs, "--threads"},
      {benchArgs + "--shapes -1", "--shapes"},
      {benchArgs + "--shapes nan", "--shapes"},
      {benchArgs + "--seed -1", "--seed"},
      {benchArgs + "--smoothness nan", "--smoothness"},
      {demoArgs + "-n nan", "--shapes"},
      {demoArgs + "-n 0", "--shapes"},
      {demoArgs + "--seed -1", "--seed"},
      {demoArgs + "--seed 18446744073709551616", "--seed"},
  };
  for (const auto& [args, flag] : cases) {
    const Result r = runCoseg(args, dir);
    EXPECT_EQ(r.status, 2) << args << ": " << r.err;
    EXPECT_EQ(lines(r.err), 1) << args << ": " << r.err;
    EXPECT_NE(r.err.find(flag), std::string::npos) << args << ": " << r.err;
    EXPECT_TRUE(r.out.empty()) << args << ": " << r.out;
    EXPECT_FALSE(fs::exists(bad)) << args;
  }
  // The whole range of --seed is taken, in plain decimal.
  Result r = runCoseg("run --no-cache --seed 18446744073709551615 --smoothness 0 --print-defaults", dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(nlohmann::json::parse(r.out)["seed"].get<uint64_t>(), 18446744073709551615ULL) << r.out;
  r = runCoseg("run --no-cache --seed 010 --print-defaults", dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(nlohmann::json::parse(r.out)["seed"].get<uint64_t>(), 10u) << "decimal, not octal: " << r.out;
}

// An output folder that cannot be made is refused before the meshes are read.
TEST_F(Cli, OutputFolderIsCheckedBeforeAnyWork) {
  const std::string family = (dir / "family").string();
  writeText(dir / "somefile", "a regular file");
  for (const fs::path& out : {dir / "somefile" / "out", dir / "somefile" / "a" / "b", dir / "somefile"}) {
    // The inputs are bad too: the folder is checked first.
    const Result r = runCoseg("-q run " + (dir / "nothing-here").string() + " " + family + " -k 3 -o " + out.string(), dir);
    EXPECT_EQ(r.status, 3) << out << ": " << r.err;
    EXPECT_EQ(lines(r.err), 1) << r.err;
    EXPECT_NE(r.err.find(out.string() + ":"), std::string::npos) << r.err;
    EXPECT_EQ(r.err.find("nothing-here"), std::string::npos) << "the folder is checked before the inputs: " << r.err;
  }
  EXPECT_TRUE(fs::is_regular_file(dir / "somefile"));
  if (::geteuid() != 0) {
    fs::create_directories(dir / "locked");
    fs::permissions(dir / "locked", fs::perms::owner_read | fs::perms::owner_exec);
    for (const fs::path& out : {dir / "locked", dir / "locked" / "out"}) {
      const Result r = runCoseg("-q run " + family + " -k 3 -o " + out.string(), dir);
      EXPECT_EQ(r.status, 3) << out << ": " << r.err;
      EXPECT_NE(r.err.find(out.string() + ":"), std::string::npos) << r.err;
    }
    fs::permissions(dir / "locked", fs::perms::owner_all);
    EXPECT_FALSE(fs::exists(dir / "locked" / "out"));
  }
  // A folder a few levels down that does not exist yet is made.
  const fs::path deep = dir / "new" / "deeper" / "out";
  const Result r = runCoseg("-q run " + family + " -k 3 --iterations 0 --restarts 1 -o " + deep.string(), dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(fs::exists(deep / "coseg.json"));
}

TEST_F(Cli, SameLabelsAtOneAndTwoThreads) {
  Result r = runCoseg("-q --threads 1 run " + (dir / "family").string() + " -k 3 -o " + (dir / "t1").string(), dir);
  ASSERT_EQ(r.status, 0) << r.err;
  r = runCoseg("-q --threads 2 run " + (dir / "family").string() + " -k 3 -o " + (dir / "t2").string(), dir);
  ASSERT_EQ(r.status, 0) << r.err;
  for (int i = 0; i < 4; ++i) {
    const std::string seg = "goblet_0" + std::to_string(i) + ".seg";
    EXPECT_EQ(slurp(dir / "t1" / seg), slurp(dir / "t2" / seg)) << seg;
    EXPECT_FALSE(slurp(dir / "t1" / seg).empty());
  }
}

TEST_F(Cli, EvalReportsAMissingPredictionAsAnError) {
  fs::create_directories(dir / "pred");
  const Result r = runCoseg("eval --gt " + (dir / "family").string() + " --pred " + (dir / "pred").string(), dir);
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.out.find("no prediction"), std::string::npos) << r.out;
}

namespace {

std::string shellQuote(const std::string& s) { return "'" + s + "'"; }

// The per-face colours of a binary little-endian PLY whose faces are
// `list uchar int vertex_indices` followed by uchar properties, red first.
std::vector<std::array<int, 3>> plyFaceColours(const fs::path& file) {
  const std::string data = slurp(file);
  const size_t end = data.find("end_header\n");
  if (end == std::string::npos) return {};
  std::istringstream header(data.substr(0, end));
  long long vertices = 0, faces = 0;
  int vertexBytes = 0, faceProperties = 0;
  std::string line, element;
  while (std::getline(header, line)) {
    std::istringstream words(line);
    std::string key, type, name;
    words >> key;
    if (key == "element") {
      long long count = 0;
      words >> element >> count;
      if (element == "vertex") vertices = count;
      if (element == "face") faces = count;
    } else if (key == "property" && element == "vertex") {
      words >> type;
      vertexBytes += type == "double" ? 8 : type == "uchar" ? 1 : 4;
    } else if (key == "property" && element == "face") {
      words >> type;
      if (type != "list") ++faceProperties;
    }
  }
  std::vector<std::array<int, 3>> colours;
  size_t at = end + 11 + static_cast<size_t>(vertices) * vertexBytes;
  for (long long f = 0; f < faces && at < data.size(); ++f) {
    at += 1 + 4 * static_cast<unsigned char>(data[at]);
    colours.push_back({static_cast<unsigned char>(data[at]), static_cast<unsigned char>(data[at + 1]),
                       static_cast<unsigned char>(data[at + 2])});
    at += faceProperties;
  }
  return colours;
}

std::vector<int> readSeg(const fs::path& file) {
  std::ifstream in(file);
  std::vector<int> labels;
  for (int l; in >> l;) labels.push_back(l);
  return labels;
}

}  // namespace

TEST_F(Cli, ExitCodesFollowOneTableForEverySubcommand) {
  const std::string family = (dir / "family").string();
  EXPECT_EQ(runCoseg("--help", dir).status, 0);
  // 2: the command line itself is wrong.
  EXPECT_EQ(runCoseg("run " + family, dir).status, 2) << "no -k";
  EXPECT_EQ(runCoseg("run " + family + " -k 3 --iterations 500", dir).status, 2);
  EXPECT_EQ(runCoseg("eval --gt " + family, dir).status, 2) << "no --pred";
  EXPECT_EQ(runCoseg("describe --no-such-flag x.off -o y", dir).status, 2);
  EXPECT_EQ(runCoseg("", dir).status, 2) << "no subcommand";
  // 1: input the method cannot work with.
  Result r = runCoseg("run " + (dir / "family" / "goblet_00.off").string() + " -k 3", dir);
  EXPECT_EQ(r.status, 1) << r.err;
  writeText(dir / "flat.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n2 0 0\n3 0 1 2\n");
  r = runCoseg("describe " + (dir / "flat.off").string() + " -o " + (dir / "flat.desc").string(), dir);
  EXPECT_EQ(r.status, 1) << r.err;
  // 3: files that cannot be read or written.
  EXPECT_EQ(runCoseg("run " + (dir / "nothing-here").string() + " " + family + " -k 3", dir).status, 3);
  EXPECT_EQ(runCoseg("describe " + (dir / "none.off").string() + " -o x.desc", dir).status, 3);
  EXPECT_EQ(runCoseg("render " + (dir / "none.off").string() + " x.seg -o x.png", dir).status, 3);
  writeText(dir / "blocker", "a file where the output folder should go");
  r = runCoseg("-q run " + family + " -k 3 --iterations 0 --restarts 1 -o " + (dir / "blocker").string(), dir);
  EXPECT_EQ(r.status, 3) << r.err;
  // A header that asks for more than the file holds is refused before any
  // allocation.
  writeText(dir / "huge.off", "OFF\n150000000 1 0\n0 0 0\n");
  r = runCoseg("describe " + (dir / "huge.off").string() + " -o x.desc", dir);
  EXPECT_EQ(r.status, 3) << r.err;
  EXPECT_NE(r.err.find("huge.off: the OFF header declares 150000000 vertices"), std::string::npos) << r.err;
#ifdef COSEG_TEST_UNDER_ASAN
  GTEST_SKIP() << "exit code 4 not checked: ASan reserves terabytes of address space, so ulimit -v stops the tool at start";
#endif
  // 4: a mesh file larger than the memory the process may have (2 GB, sparse
  // on disk, under a 1 GB limit).
  writeText(dir / "big.off", "OFF\n3 1 0\n");
  fs::resize_file(dir / "big.off", std::uintmax_t(2) << 30);
  const std::string limited = "ulimit -v 1000000; " + std::string(COSEG_BINARY_DIR) + "/coseg describe " +
                              (dir / "big.off").string() + " -o x.desc 2>" + (dir / "stderr").string();
  const int rc = std::system(("sh -c " + shellQuote(limited)).c_str());
  EXPECT_EQ(WIFEXITED(rc) ? WEXITSTATUS(rc) : -1, 4) << slurp(dir / "stderr");
  EXPECT_NE(slurp(dir / "stderr").find("coseg: not enough memory"), std::string::npos) << slurp(dir / "stderr");
  fs::remove(dir / "big.off");
}

TEST_F(Cli, VersionNamesTheReleaseAndTheCommit) {
  const Result r = runCoseg("--version", dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(r.out.rfind("coseg 0.", 0), 0u) << r.out;
  if (!fs::exists(fs::path(COSEG_SOURCE_DIR) / ".git")) GTEST_SKIP() << "not a git checkout: the commit is 'unknown'";
  const int rc = std::system(("git -C " + std::string(COSEG_SOURCE_DIR) + " rev-parse --short=12 HEAD >" +
                              (dir / "head").string() + " 2>/dev/null").c_str());
  ASSERT_EQ(rc, 0);
  std::string head = slurp(dir / "head");
  head.erase(head.find_last_not_of("\n") + 1);
  EXPECT_NE(r.out.find("(commit " + head), std::string::npos) << r.out << " vs HEAD " << head;
}

TEST_F(Cli, EverySubcommandHasHelpWithAnExample) {
  for (const std::string sub : {"demo", "run", "apply", "eval", "describe", "render", "bench"}) {
    const Result r = runCoseg(sub + " --help", dir);
    EXPECT_EQ(r.status, 0) << sub;
    const size_t example = r.out.find("Example");
    ASSERT_NE(example, std::string::npos) << sub << ":\n" << r.out;
    EXPECT_NE(r.out.find("coseg " + sub + " ", example), std::string::npos) << sub << ":\n" << r.out;
  }
  const Result top = runCoseg("--help", dir);
  EXPECT_NE(top.out.find("Exit codes"), std::string::npos) << top.out;
}

TEST_F(Cli, QuietSaysNothingAndVerboseSaysWhatHappened) {
  const std::string family = (dir / "family").string();
  Result r = runCoseg("run " + family + " -k 3 --restarts 2 --quiet -o " + (dir / "q").string(), dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(r.out, "");
  EXPECT_EQ(r.err, "");
  r = runCoseg("-v run " + family + " -k 3 --restarts 2 -o " + (dir / "v").string(), dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("coseg run: 4 shapes, k = 3"), std::string::npos) << r.out;
  for (const char* what : {"goblet_03.off: ", " triangles, ", "restart 1: seed 1, crease ", "restart 2: seed ",
                           "iteration 1: energy ", "seconds: graph ", "coseg: shapes 4/4"})
    EXPECT_NE(r.err.find(what), std::string::npos) << what << " in\n" << r.err;
  EXPECT_EQ(occurrences(r.err, "(kept)"), 1) << r.err;
  EXPECT_EQ(slurp(dir / "q" / "goblet_00.seg"), slurp(dir / "v" / "goblet_00.seg"));
  EXPECT_EQ(runCoseg("-q -v demo -o " + (dir / "x").string(), dir).status, 2) << "--quiet and --verbose exclude each other";
}

TEST_F(Cli, ProgressIsABarOnATerminalAndLinesOtherwise) {
  // script(1) gives the run a pseudo-terminal.
  const std::string cmd = std::string(COSEG_BINARY_DIR) + "/coseg run " + (dir / "family").string() +
                          " -k 3 --restarts 1 -o " + (dir / "tty").string();
  // stdin from /dev/null: with none at all, script(1) runs nothing.
  const int rc =
      std::system(("script -qec " + shellQuote(cmd) + " /dev/null </dev/null >" + (dir / "tty.txt").string()).c_str());
  ASSERT_EQ(WIFEXITED(rc) ? WEXITSTATUS(rc) : -1, 0) << slurp(dir / "tty.txt");
  const std::string screen = slurp(dir / "tty.txt");
  EXPECT_NE(screen.find("\rshapes       [........................]    0/4   "), std::string::npos) << screen;
  EXPECT_NE(screen.find("\rshapes       [########################]    4/4   "), std::string::npos) << screen;
  EXPECT_NE(screen.find("\rrefine       [########################]    1/1   "), std::string::npos) << screen;
  EXPECT_NE(screen.find(" s\r\n"), std::string::npos) << "the elapsed seconds end each finished bar: " << screen;
  const Result plain = runCoseg("run " + (dir / "family").string() + " -k 3 --restarts 1 -o " + (dir / "plain").string(), dir);
  ASSERT_EQ(plain.status, 0) << plain.err;
  EXPECT_NE(plain.err.find("coseg: shapes 0/4\ncoseg: shapes 4/4\n"), std::string::npos) << plain.err;
  EXPECT_EQ(plain.err.find('\r'), std::string::npos) << plain.err;
}

TEST_F(Cli, MeshListsNameTheShapesOfARun) {
  // A list in its own folder, with relative names, a comment and a blank line.
  fs::create_directories(dir / "lists");
  writeText(dir / "lists" / "goblets.txt",
            "# the demo family\n../family/goblet_00.off\n\n   ../family/goblet_01.off\n" + (dir / "family" / "goblet_02.off").string() +
                "\n../family/goblet_03.off\n");
  Result r = runCoseg("-q run @" + (dir / "lists" / "goblets.txt").string() + " -k 3 -o " + (dir / "listed").string(), dir);
  ASSERT_EQ(r.status, 0) << r.err;
  r = runCoseg("-q run " + (dir / "family").string() + " -k 3 -o " + (dir / "folder").string(), dir);
  ASSERT_EQ(r.status, 0) << r.err;
  for (int i = 0; i < 4; ++i) {
    const std::string seg = "goblet_0" + std::to_string(i) + ".seg";
    EXPECT_EQ(slurp(dir / "listed" / seg), slurp(dir / "folder" / seg)) << seg;
  }
  writeText(dir / "lists" / "typo.txt", "../family/goblet_00.off\n# next\n../family/goblet_9.off\n");
  r = runCoseg("-q run @" + (dir / "lists" / "typo.txt").string() + " -k 3 -o " + (dir / "typo").string(), dir);
  EXPECT_EQ(r.status, 3);
  EXPECT_NE(r.err.find("typo.txt: line 3: "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("goblet_9.off: no such file or folder"), std::string::npos) << r.err;
  EXPECT_EQ(lines(r.err), 1) << r.err;
  writeText(dir / "lists" / "empty.txt", "# nothing yet\n\n");
  r = runCoseg("-q run @" + (dir / "lists" / "empty.txt").string() + " -k 3", dir);
  EXPECT_EQ(r.status, 3);
  EXPECT_NE(r.err.find("empty.txt: the mesh list names no mesh"), std::string::npos) << r.err;
  r = runCoseg("-q run @" + (dir / "lists" / "absent.txt").string() + " -k 3", dir);
  EXPECT_EQ(r.status, 3);
  EXPECT_NE(r.err.find("absent.txt: no such mesh list"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "typo"));
}

// A signal stops a run at its next step: the exit code is 128 + the signal,
// and nothing is written. 50 restarts would take a minute; the run must end
// within 2 s of the signal (the refinement reads the flag before every
// iteration and every shape's graph cut).
TEST_F(Cli, SigintAndSigtermStopARunAndWriteNothing) {
  for (const auto& [name, code] : std::vector<std::pair<std::string, int>>{{"INT", 130}, {"TERM", 143}}) {
    const fs::path out = dir / ("out-" + name), err = dir / ("err-" + name);
    const std::string script =
        std::string(COSEG_BINARY_DIR) + "/coseg run " + (dir / "family").string() + " -k 3 --restarts 50 --no-cache -o " +
        out.string() + " 2>" + err.string() + " & pid=$!; i=0; " +
        "while ! grep -q \"initial 1/50 1/1\" " + err.string() + " && [ $i -lt 600 ]; do sleep 0.1; i=$((i+1)); done; " +
        "start=$(date +%s%N); kill -" + name + " $pid; wait $pid; rc=$?; " +
        "echo $rc $(( ($(date +%s%N) - start) / 1000000 )) >" + (dir / "rc").string();
    ASSERT_EQ(std::system(("sh -c " + shellQuote(script)).c_str()), 0);
    std::istringstream result(slurp(dir / "rc"));
    int rc = -1, milliseconds = -1;
    result >> rc >> milliseconds;
    EXPECT_EQ(rc, code) << name << ": " << slurp(err);
    EXPECT_LT(milliseconds, 2000) << name << ": the run went on after the signal";
    const std::string text = slurp(err);
    EXPECT_NE(text.find("coseg: interrupted by SIG" + name + "; nothing written\n"), std::string::npos) << text;
    EXPECT_FALSE(fs::exists(out)) << name;
  }
}

// --resume: a run stopped by SIGTERM keeps the shapes and restarts it
// finished beside the output folder; the same command takes them up (their
// restarts do not run again), writes the labels of a run never stopped and
// removes the state. A state of other options is refused by name.
TEST_F(Cli, ResumeContinuesAStoppedRunWithTheLabelsOfAnUnstoppedOne) {
  const fs::path out = dir / "out", err = dir / "err", state = dir / "out.coseg-checkpoint";
  const std::string run = std::string(COSEG_BINARY_DIR) + "/coseg run " + (dir / "family").string() +
                          " -k 3 --restarts 12 --no-cache --resume -o " + out.string();
  const std::string script = run + " 2>" + err.string() + " & pid=$!; i=0; " + "while ! grep -q \"initial 4/12 1/1\" " +
                             err.string() + " && [ $i -lt 2400 ]; do sleep 0.05; i=$((i+1)); done; " +
                             "kill -TERM $pid; wait $pid; echo $? >" + (dir / "rc").string();
  ASSERT_EQ(std::system(("sh -c " + shellQuote(script)).c_str()), 0);
  EXPECT_EQ(std::stoi(slurp(dir / "rc")), 143) << slurp(err);
  EXPECT_FALSE(fs::exists(out));
  for (int i = 0; i < 4; ++i) EXPECT_TRUE(fs::exists(state / ("shape-" + std::to_string(i) + ".bin"))) << i;
  for (int r = 0; r < 3; ++r) EXPECT_TRUE(fs::exists(state / ("restart-k3-" + std::to_string(r) + ".bin"))) << r;

  Result r = runCoseg("-q run " + (dir / "family").string() + " -k 4 --restarts 12 --no-cache --resume -o " + out.string(), dir);
  EXPECT_EQ(r.status, 1);
  EXPECT_EQ(lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find(state.string() + ": the state of an interrupted run of other inputs or options"), std::string::npos)
      << r.err;
  EXPECT_TRUE(fs::exists(state)) << "a refused state is left as it was";

  r = runCoseg(run.substr(run.find(" run ") + 1), dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(r.err.find("initial 1/12"), std::string::npos) << "a kept restart ran again:\n" << r.err;
  EXPECT_NE(r.err.find("initial 12/12"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(state)) << "a finished run removes its state";
  r = runCoseg("-q run " + (dir / "family").string() + " -k 3 --restarts 12 --no-cache -o " + (dir / "fresh").string(), dir);
  ASSERT_EQ(r.status, 0) << r.err;
  for (int i = 0; i < 4; ++i) {
    const std::string seg = "goblet_0" + std::to_string(i) + ".seg";
    EXPECT_EQ(slurp(out / seg), slurp(dir / "fresh" / seg)) << seg;
  }
}

TEST_F(Cli, ObjExportAndMeshLabReadsThePlyColours) {
  Result r = runCoseg("-q run " + (dir / "family").string() + " -k 3 --restarts 1 --obj -o " + (dir / "out").string(), dir);
  ASSERT_EQ(r.status, 0) << r.err;
  for (int i = 0; i < 4; ++i)
    for (const char* ext : {".obj", ".mtl"})
      EXPECT_TRUE(fs::exists(dir / "out" / ("goblet_0" + std::to_string(i) + ext))) << i << ext;
  const std::vector<int> labels = readSeg(dir / "out" / "goblet_00.seg");
  const std::vector<std::array<int, 3>> ours = plyFaceColours(dir / "out" / "goblet_00.ply");
  ASSERT_EQ(ours.size(), labels.size());
  for (size_t f = 0; f < labels.size(); ++f) {
    const auto c = coseg::labelColor(labels[f]);
    ASSERT_EQ(ours[f], (std::array<int, 3>{c[0], c[1], c[2]})) << "face " << f;
  }
  // MeshLab (meshlabserver, run under Xvfb) opens the PLY with its face
  // colours: it writes back what it read. (Debian 12's MeshLab 2020.09
  // aborts on every OBJ file, Debian bug #1054006, so the OBJ is checked by
  // the labels test alone.)
  if (std::system("command -v meshlabserver >/dev/null && command -v xvfb-run >/dev/null") != 0)
    GTEST_SKIP() << "meshlabserver or xvfb-run not installed (make test installs them)";
  for (const char* input : {"goblet_00.ply"}) {
    const fs::path back = dir / (std::string("meshlab-") + input + ".ply");
    const std::string cmd = "cd " + (dir / "out").string() + " && xvfb-run -a meshlabserver -i " + input + " -o " +
                            back.string() + " -m fc >" + (dir / "meshlab.log").string() + " 2>&1";
    ASSERT_EQ(std::system(cmd.c_str()), 0) << slurp(dir / "meshlab.log");
    const std::vector<std::array<int, 3>> theirs = plyFaceColours(back);
    ASSERT_EQ(theirs.size(), ours.size()) << input << ": " << slurp(dir / "meshlab.log");
    int differ = 0;
    for (size_t f = 0; f < ours.size(); ++f) differ += theirs[f] != ours[f];
    EXPECT_EQ(differ, 0) << input << ": faces whose colour MeshLab read differently";
  }
}

TEST_F(Cli, GltfInputGivesTheLabelsOfTheSameMeshInOff) {
  // The demo shapes at float precision, once as OFF and once as GLB.
  fs::create_directories(dir / "off");
  fs::create_directories(dir / "glb");
  for (int i = 0; i < 4; ++i) {
    const std::string stem = "goblet_0" + std::to_string(i);
    coseg::Mesh m = coseg::loadMesh((dir / "family" / (stem + ".off")).string());
    // The same float positions, in the file's units, in both files.
    const Eigen::MatrixXd P = coseg::filePositions(m);
    std::vector<float> xyz;
    for (Eigen::Index v = 0; v < P.rows(); ++v)
      for (int c = 0; c < 3; ++c) xyz.push_back(static_cast<float>(P(v, c)));
    for (Eigen::Index v = 0; v < m.V.rows(); ++v)
      for (int c = 0; c < 3; ++c) m.V(v, c) = xyz[3 * v + c];
    m.unit = 1;
    m.origin.setZero();
    std::vector<uint32_t> triangles(m.F.data(), m.F.data() + m.F.size());
    for (Eigen::Index t = 0; t < m.F.rows(); ++t)
      for (int c = 0; c < 3; ++c) triangles[3 * t + c] = static_cast<uint32_t>(m.F(t, c));
    coseg::saveMesh(m, (dir / "off" / (stem + ".off")).string(), coseg::MeshFormat::Off);
    coseg::testing::GltfFile glb;
    glb.addPositions(xyz);
    glb.addIndices(triangles);
    glb.writeGlb((dir / "glb" / (stem + ".glb")).string(),
                 R"("scenes":[{"nodes":[0]}],"nodes":[{"mesh":0}],"meshes":[{"primitives":[{"attributes":{"POSITION":0},"indices":1}]}])");
  }
  Result r = runCoseg("-q run " + (dir / "off").string() + " -k 3 --restarts 1 -o " + (dir / "from-off").string(), dir);
  ASSERT_EQ(r.status, 0) << r.err;
  r = runCoseg("-q run " + (dir / "glb").string() + " -k 3 --restarts 1 -o " + (dir / "from-glb").string(), dir);
  ASSERT_EQ(r.status, 0) << r.err;
  for (int i = 0; i < 4; ++i) {
    const std::string seg = "goblet_0" + std::to_string(i) + ".seg";
    EXPECT_FALSE(slurp(dir / "from-glb" / seg).empty()) << seg;
    EXPECT_EQ(slurp(dir / "from-glb" / seg), slurp(dir / "from-off" / seg)) << seg;
  }
}

// --human on eval and bench: the human measures are reported; a missing or
// wrong-length human segmentation is refused with one line naming the file,
// a non-zero exit, and nothing on stdout or in the JSON file.
TEST_F(Cli, HumanSegmentationsAreScoredAndBadOnesRefused) {
  // Each goblet's truth is its one human segmentation, and its prediction.
  std::vector<std::string> stems;
  for (int i = 0; i < 4; ++i) stems.push_back("goblet_0" + std::to_string(i));
  fs::create_directories(dir / "pred");
  std::map<int, double> partShare;
  for (const std::string& stem : stems) {
    const coseg::Mesh mesh = coseg::loadMesh((dir / "family" / (stem + ".off")).string());
    const Eigen::VectorXi truth =
        coseg::readLabels((dir / "family" / (stem + "_labels.txt")).string(), coseg::LabelFormat::Labeled,
                          mesh.inputFaceCount)
            .label;
    fs::create_directories(dir / "human" / stem);
    coseg::writeSeg((dir / "human" / stem / (stem + "_0.seg")).string(), truth);
    coseg::writeSeg((dir / "pred" / (stem + ".seg")).string(), truth);
    // Each part's mean share of the goblets' area, for bench's parts_missing.
    const Eigen::VectorXd area = coseg::triangleAreas(mesh);
    for (Eigen::Index t = 0; t < area.size(); ++t)
      partShare[truth[mesh.inputFace[t]]] += area[t] / area.sum() / static_cast<double>(stems.size());
  }
  const std::string evalArgs = "eval --gt " + (dir / "family").string() + " --pred " + (dir / "pred").string() +
                               " --human " + (dir / "human").string() + " --json";
  Result r = runCoseg(evalArgs, dir);
  ASSERT_EQ(r.status, 0) << r.err;
  const nlohmann::json scored = nlohmann::json::parse(r.out.substr(r.out.rfind("\n{") + 1));
  EXPECT_EQ(scored["human_segmentations"], 4);
  EXPECT_EQ(scored["shapes"][0]["human_segmentations"], 1);
  for (const char* key : {"human_rand_index_error", "human_rand_index_error_area", "human_rand_index_error_labels",
                          "human_cut_discrepancy", "human_hamming", "human_hamming_rm", "human_hamming_rf",
                          "human_gce", "human_lce"})
    EXPECT_TRUE(scored[key].is_number()) << key;
  // The labels as they are against themselves: no error.
  EXPECT_EQ(scored["human_rand_index_error_labels"], 0.0);

  const std::string benchArgs = "-q bench " + dir.string() + " --categories family --iterations 1 --human " +
                                (dir / "human").string() + " --json " + (dir / "bench.jsonl").string();
  r = runCoseg(benchArgs, dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("hRI%"), std::string::npos) << r.out;
  const nlohmann::json line = nlohmann::json::parse(slurp(dir / "bench.jsonl"));
  EXPECT_EQ(line["human_segmentations"], 4);
  // The parts found: the smallest truth part's share is the least, over the
  // parts, of its mean share of each goblet's area; a cluster below half of
  // it counts as a missing part.
  double smallest = 1;
  for (const auto& [part, share] : partShare) smallest = std::min(smallest, share);
  EXPECT_NEAR(line["smallest_truth_share"].get<double>(), smallest, 1e-9) << line;
  EXPECT_EQ(line["parts_missing"].get<int>() == 0,
            line["smallest_cluster_share"].get<double>() >= 0.5 * smallest) << line;
  EXPECT_NE(r.out.find(" miss "), std::string::npos) << r.out;
  EXPECT_TRUE(line["human_rand_index_error"].is_number()) << line;
  EXPECT_TRUE(line["human_cut_discrepancy"].is_number()) << line;
  // The run's stages, each timed, fit inside the category's own seconds.
  double stages = 0;
  for (const char* stage : {"graph", "descriptors", "patches", "initial", "refine"}) {
    ASSERT_TRUE(line["stage_seconds"][stage].is_number()) << stage << ": " << line;
    EXPECT_GE(line["stage_seconds"][stage].get<double>(), 0.0) << stage;
    stages += line["stage_seconds"][stage].get<double>();
  }
  EXPECT_GT(line["stage_seconds"]["refine"].get<double>(), 0.0) << line;
  EXPECT_LE(stages, line["seconds"].get<double>() + 1e-6) << line;

  const auto expectRefused = [&](const std::string& file) {
    fs::remove(dir / "bench.jsonl");
    for (const std::string& args : {evalArgs, benchArgs}) {
      const Result refused = runCoseg(args, dir);
      EXPECT_NE(refused.status, 0) << args;
      EXPECT_EQ(lines(refused.err), 1) << refused.err;
      EXPECT_NE(refused.err.find(file), std::string::npos) << refused.err;
      EXPECT_EQ(refused.out, "") << args;
    }
    EXPECT_FALSE(fs::exists(dir / "bench.jsonl")) << "a refused bench writes no JSON";
  };
  // Wrong length: one label short.
  const fs::path bad = dir / "human" / "goblet_02" / "goblet_02_0.seg";
  std::string text = slurp(bad);
  text.erase(text.rfind('\n', text.size() - 2) + 1);
  writeText(bad, text);
  expectRefused(bad.string() + ": has ");
  // Missing: goblet_02's folder is empty.
  fs::remove(bad);
  expectRefused((dir / "human" / "goblet_02" / "goblet_02_<n>.seg").string());
}

// The memory estimate: recorded beside the measured peak and above it; a set
// estimated to need more than --max-memory is refused in one line before any
// work, with exit code 4 and nothing written.
TEST_F(Cli, MemoryIsEstimatedAndASetThatWouldNotFitIsRefused) {
  Result r = runCoseg("-q run " + (dir / "family").string() + " -k 3 --iterations 2 --restarts 1 --no-cache -o " +
                          (dir / "out").string(),
                      dir);
  ASSERT_EQ(r.status, 0) << r.err;
  const nlohmann::json record = nlohmann::json::parse(slurp(dir / "out" / "coseg.json"));
  ASSERT_TRUE(record["estimated_peak_mib"].is_number()) << record.dump().substr(0, 300);
  // Under AddressSanitizer the process also holds its shadow memory and
  // quarantine, which the estimate does not count.
#if defined(__SANITIZE_ADDRESS__)
  constexpr bool sanitized = true;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
  constexpr bool sanitized = true;
#else
  constexpr bool sanitized = false;
#endif
#else
  constexpr bool sanitized = false;
#endif
  if (!sanitized) EXPECT_GE(record["estimated_peak_mib"].get<double>(), record["peak_rss_mib"].get<double>());
  r = runCoseg("-q run " + (dir / "family").string() + " -k 3 --max-memory 0.001 -o " + (dir / "small").string(), dir);
  EXPECT_EQ(r.status, 4) << r.err;
  EXPECT_EQ(lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("--max-memory"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("GiB"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "small")) << "a refused run writes nothing";
  r = runCoseg("-q run " + (dir / "family").string() + " -k 3 --max-memory -1 -o " + (dir / "small").string(), dir);
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.err.find("--max-memory"), std::string::npos) << r.err;
}

// demo --faces: every member within 20% of the count asked for.
TEST_F(Cli, DemoFacesSetsTheMembersSize) {
  const Result r = runCoseg("-q demo --kind table -n 3 --faces 3000 -o " + (dir / "sized").string(), dir);
  ASSERT_EQ(r.status, 0) << r.err;
  int members = 0;
  for (const auto& entry : fs::directory_iterator(dir / "sized")) {
    if (entry.path().extension() != ".off") continue;
    ++members;
    std::ifstream in(entry.path());
    std::string magic;
    long vertices = 0, faces = 0;
    in >> magic >> vertices >> faces;
    EXPECT_GE(faces, 2400) << entry.path();
    EXPECT_LE(faces, 3600) << entry.path();
  }
  EXPECT_EQ(members, 3);
  EXPECT_NE(runCoseg("-q demo -n 2 --faces -5 -o " + (dir / "bad").string(), dir).status, 0);
}

TEST_F(Cli, RunWritesAModelAndApplyLabelsNewShapesWithIt) {
  const std::string family = (dir / "family").string(), out = (dir / "out").string();
  Result r = runCoseg("-q run " + family + " -k 3 --restarts 1 --names bowl,stem,base -o " + out, dir);
  ASSERT_EQ(r.status, 0) << r.err;
  ASSERT_TRUE(fs::exists(dir / "out" / "model.coseg"));
  const nlohmann::json run = nlohmann::json::parse(slurp(dir / "out" / "coseg.json"));
  EXPECT_EQ(run["model"], "model.coseg");
  EXPECT_EQ(run["part_names"], nlohmann::json({"bowl", "stem", "base"}));
  const auto files = run["files"].get<std::vector<std::string>>();
  EXPECT_NE(std::find(files.begin(), files.end(), "model.coseg"), files.end());

  ASSERT_EQ(runCoseg("-q demo -n 2 --seed 9 -o " + (dir / "new").string(), dir).status, 0);
  const std::string model = (dir / "out" / "model.coseg").string();
  r = runCoseg("apply --model " + model + " " + (dir / "new").string() + " -o " + (dir / "applied").string(), dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("coseg apply: 2 shapes labeled"), std::string::npos) << r.out;
  const nlohmann::json applied = nlohmann::json::parse(slurp(dir / "applied" / "coseg.json"));
  ASSERT_EQ(applied["apply"]["shapes"].size(), 2u) << applied.dump();
  EXPECT_EQ(applied["part_names"], nlohmann::json({"bowl", "stem", "base"}));
  for (int i = 0; i < 2; ++i) {
    const std::string stem = "goblet_0" + std::to_string(i);
    const coseg::Mesh mesh = coseg::loadMesh((dir / "new" / (stem + ".off")).string());
    const coseg::FaceLabels seg = coseg::readLabels((dir / "applied" / (stem + ".seg")).string(), coseg::LabelFormat::Psb,
                                                    mesh.inputFaceCount);
    EXPECT_GE(seg.label.minCoeff(), 0);
    EXPECT_LT(seg.label.maxCoeff(), 3);
    EXPECT_TRUE(fs::exists(dir / "applied" / (stem + ".ply")));
    std::ifstream conf(dir / "applied" / (stem + ".conf"));
    int count = 0;
    for (double c; conf >> c; ++count) ASSERT_TRUE(c >= 0 && c <= 1) << c;
    EXPECT_EQ(count, mesh.inputFaceCount);
    const double fit = applied["apply"]["shapes"][i]["fit"].get<double>();
    EXPECT_TRUE(fit >= 0 && fit <= 1) << fit;
  }
  // The same labels at 1 and 2 threads.
  r = runCoseg("-q --threads 1 apply --model " + model + " " + (dir / "new").string() + " -o " + (dir / "one").string(), dir);
  ASSERT_EQ(r.status, 0) << r.err;
  for (const char* stem : {"goblet_00", "goblet_01"})
    EXPECT_EQ(slurp(dir / "one" / (std::string(stem) + ".seg")), slurp(dir / "applied" / (std::string(stem) + ".seg")));
}

TEST_F(Cli, ABadModelOrPartNamesAreRefusedInOneLine) {
  const std::string family = (dir / "family").string();
  Result r = runCoseg("-q run " + family + " -k 3 --restarts 1 --iterations 1 --names bowl,stem -o " +
                          (dir / "out").string(), dir);
  EXPECT_EQ(r.status, 1) << r.err;
  EXPECT_EQ(lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("--names gives 2 names for k = 3"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "out"));

  ASSERT_EQ(runCoseg("-q run " + family + " -k 3 --restarts 1 --iterations 1 -o " + (dir / "out").string(), dir).status, 0);
  const std::string text = slurp(dir / "out" / "model.coseg");
  writeText(dir / "cut.coseg", text.substr(0, text.size() / 3));
  r = runCoseg("apply --model " + (dir / "cut.coseg").string() + " " + family + " -o " + (dir / "applied").string(), dir);
  EXPECT_EQ(r.status, 3) << r.err;
  EXPECT_EQ(lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("cut.coseg: not a coseg model, or cut short"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "applied"));
  r = runCoseg("apply --model " + (dir / "none.coseg").string() + " " + family + " -o " + (dir / "applied").string(), dir);
  EXPECT_EQ(r.status, 3) << r.err;
  EXPECT_NE(r.err.find("none.coseg"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "applied"));
}

TEST_F(Cli, LevelsNestAndAreWrittenBesideTheFinestLabels) {
  const std::string out = (dir / "out").string();
  const Result r = runCoseg("-q run " + (dir / "family").string() + " -k 3,2 --restarts 1 -o " + out, dir);
  ASSERT_EQ(r.status, 0) << r.err;
  const nlohmann::json run = nlohmann::json::parse(slurp(dir / "out" / "coseg.json"));
  ASSERT_EQ(run["hierarchy"]["levels"], nlohmann::json({2, 3})) << run["hierarchy"].dump();
  const auto parent = run["hierarchy"]["parent"][0].get<std::vector<int>>();
  ASSERT_EQ(parent.size(), 3u);
  std::set<int> coarse(parent.begin(), parent.end());
  EXPECT_EQ(coarse, (std::set<int>{0, 1}));
  EXPECT_EQ(run["options"]["clusters"], 3);
  for (int i = 0; i < 4; ++i) {
    const std::string stem = "goblet_0" + std::to_string(i);
    std::ifstream fine(dir / "out" / (stem + ".seg")), two(dir / "out" / (stem + ".k2.seg"));
    ASSERT_TRUE(two.good()) << stem;
    int f, c, faces = 0;
    // Every face's coarse label is its fine label's parent: each fine part lies in one coarse part.
    while (fine >> f && two >> c) {
      ASSERT_GE(f, 0);
      ASSERT_LT(f, 3);
      EXPECT_EQ(c, parent[f]) << stem << " face " << faces;
      ++faces;
    }
    EXPECT_GT(faces, 0);
    EXPECT_FALSE(two >> c) << stem << ".k2.seg has more lines than " << stem << ".seg";
  }
  const Result bad = runCoseg("-q run " + (dir / "family").string() + " -k 3,3 -o " + out, dir);
  EXPECT_EQ(bad.status, 2);
  EXPECT_NE(bad.err.find("-k/--clusters 3,3"), std::string::npos) << bad.err;
}
