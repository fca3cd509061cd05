// SPDX-License-Identifier: GPL-3.0-or-later
// The defect corpus: each kind of defect that real collections hold, in each
// format where it can occur, generated here and run through `coseg run`
// beside a good mesh. A defect is either processed (exit 0, one warning line
// naming the file, one label per input face) or refused (one line naming
// the file and the problem, and nothing written). docs/mesh.md, "Defects".
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstring>
#include <functional>
#include <map>
#include <set>
#include <vector>

#include "common/cli_run.hpp"
#include "common/test_data.hpp"

namespace fs = std::filesystem;
using coseg::testing::CliResult;
using coseg::testing::lineCount;
using coseg::testing::runCoseg;
using coseg::testing::slurp;
using coseg::testing::writeText;

namespace {

// A polygon mesh as a file holds it: corners may point anywhere.
struct Soup {
  std::vector<std::array<double, 3>> v;
  std::vector<std::vector<long>> f;
};

// A closed UV sphere of 16 x 10 cells (288 triangles), centred at `c`.
Soup sphere(std::array<double, 3> c = {0, 0, 0}) {
  Soup s;
  const int lon = 16, lat = 10;
  const double pi = std::acos(-1.0);
  s.v.push_back({c[0], c[1], c[2] + 1});
  for (int i = 1; i < lat; ++i)
    for (int j = 0; j < lon; ++j) {
      const double t = pi * i / lat, p = 2 * pi * j / lon;
      s.v.push_back({c[0] + std::sin(t) * std::cos(p), c[1] + std::sin(t) * std::sin(p), c[2] + std::cos(t)});
    }
  s.v.push_back({c[0], c[1], c[2] - 1});
  const long south = static_cast<long>(s.v.size()) - 1;
  auto at = [&](int i, int j) { return 1 + (i - 1) * lon + (j % lon); };
  for (int j = 0; j < lon; ++j) s.f.push_back({0, at(1, j), at(1, j + 1)});
  for (int i = 1; i + 1 < lat; ++i)
    for (int j = 0; j < lon; ++j) {
      s.f.push_back({at(i, j), at(i + 1, j), at(i + 1, j + 1)});
      s.f.push_back({at(i, j), at(i + 1, j + 1), at(i, j + 1)});
    }
  for (int j = 0; j < lon; ++j) s.f.push_back({at(lat - 1, j), south, at(lat - 1, j + 1)});
  return s;
}

std::string number(double x) {
  if (std::isnan(x)) return "nan";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", x);
  return buf;
}

// The vertex and face lines of OFF and ASCII PLY: "x y z", "n i j k ...".
std::string countedLines(const Soup& s) {
  std::string t;
  for (const auto& p : s.v) t += number(p[0]) + " " + number(p[1]) + " " + number(p[2]) + "\n";
  for (const auto& f : s.f) {
    t += std::to_string(f.size());
    for (long i : f) t += " " + std::to_string(i);
    t += "\n";
  }
  return t;
}

std::string off(const Soup& s) {
  return "OFF\n" + std::to_string(s.v.size()) + " " + std::to_string(s.f.size()) + " 0\n" + countedLines(s);
}

std::string obj(const Soup& s) {
  std::string t;
  for (const auto& p : s.v) t += "v " + number(p[0]) + " " + number(p[1]) + " " + number(p[2]) + "\n";
  for (const auto& f : s.f) {
    t += "f";
    for (long i : f) t += " " + std::to_string(i + 1);
    t += "\n";
  }
  return t;
}

std::string plyHeader(const Soup& s, const char* format) {
  return std::string("ply\nformat ") + format + " 1.0\nelement vertex " + std::to_string(s.v.size()) +
         "\nproperty double x\nproperty double y\nproperty double z\nelement face " + std::to_string(s.f.size()) +
         "\nproperty list uint int vertex_indices\nend_header\n";
}

std::string plyAscii(const Soup& s) { return plyHeader(s, "ascii") + countedLines(s); }

template <typename T>
void put(std::string& out, T x) {
  char b[sizeof(T)];
  std::memcpy(b, &x, sizeof(T));
  out.append(b, sizeof(T));
}

std::string plyBinary(const Soup& s) {
  std::string t = plyHeader(s, "binary_little_endian");
  for (const auto& p : s.v)
    for (double x : p) put<double>(t, x);
  for (const auto& f : s.f) {
    put<uint32_t>(t, static_cast<uint32_t>(f.size()));
    for (long i : f) put<int32_t>(t, static_cast<int32_t>(i));
  }
  return t;
}

// STL holds triangles by their corners: polygons are fanned, and a corner
// out of range cannot be written (such soups are not written as STL).
std::vector<std::array<std::array<double, 3>, 3>> triangles(const Soup& s) {
  std::vector<std::array<std::array<double, 3>, 3>> out;
  for (const auto& f : s.f)
    for (size_t c = 1; c + 1 < f.size(); ++c) out.push_back({s.v[f[0]], s.v[f[c]], s.v[f[c + 1]]});
  return out;
}

std::string stlAscii(const Soup& s) {
  std::string t = "solid defect\n";
  for (const auto& tri : triangles(s)) {
    t += "facet normal 0 0 0\nouter loop\n";
    for (const auto& p : tri) t += "vertex " + number(p[0]) + " " + number(p[1]) + " " + number(p[2]) + "\n";
    t += "endloop\nendfacet\n";
  }
  return t + "endsolid defect\n";
}

std::string stlBinary(const Soup& s) {
  const auto tris = triangles(s);
  std::string t(80, ' ');
  put<uint32_t>(t, static_cast<uint32_t>(tris.size()));
  for (const auto& tri : tris) {
    for (int i = 0; i < 3; ++i) put<float>(t, 0);
    for (const auto& p : tri)
      for (double x : p) put<float>(t, static_cast<float>(x));
    put<uint16_t>(t, 0);
  }
  return t;
}

struct Format {
  const char* name;
  const char* ext;
  std::string (*write)(const Soup&);
  bool indexed;  // corners are indices (not STL)
};

const std::vector<Format> kFormats = {{"off", ".off", off, true},
                                      {"obj", ".obj", obj, true},
                                      {"ply-ascii", ".ply", plyAscii, true},
                                      {"ply-binary", ".ply", plyBinary, true},
                                      {"stl-ascii", ".stl", stlAscii, false},
                                      {"stl-binary", ".stl", stlBinary, false}};

// What coseg must do with a defect.
enum class Expect { Processed, Refused };

struct Defect {
  const char* name;
  std::function<Soup()> make;
  Expect expect;
  const char* message;  // in the warning or the error
  bool needsIndices;    // cannot occur in STL
};

Soup scaled(double by) {
  Soup s = sphere();
  for (auto& p : s.v)
    for (double& x : p) x *= by;
  return s;
}

const std::vector<Defect>& defects() {
  static const std::vector<Defect> all = {
      {"huge-vertex", [] { Soup s = sphere(); s.v.push_back({1e19, 0, 0}); s.f.push_back({0, 1, long(s.v.size()) - 1}); return s; },
       Expect::Processed, "", false},
      {"tiny-units", [] { return scaled(1e-20); }, Expect::Processed, "", false},
      {"huge-units", [] { return scaled(1e20); }, Expect::Processed, "", false},
      {"nan-coordinate", [] { Soup s = sphere(); s.v[5][1] = std::nan(""); return s; }, Expect::Refused,
       "non-finite coordinate", false},
      {"unreferenced-vertices", [] { Soup s = sphere(); s.v.push_back({5, 5, 5}); s.v.push_back({-7, 1, 0}); return s; },
       Expect::Processed, "2 unreferenced vertices (removed)", true},
      {"index-out-of-range", [] { Soup s = sphere(); s.f[3][1] = 100000; return s; }, Expect::Refused, "vertex", true},
      {"zero-area-faces", [] { Soup s = sphere(); s.f.push_back({3, 3, 4}); s.f.push_back({5, 6, 6}); return s; },
       Expect::Processed, "zero-area faces", true},
      {"duplicate-faces", [] { Soup s = sphere(); s.f.push_back(s.f[10]); s.f.push_back(s.f[11]); return s; },
       Expect::Processed, "2 duplicate faces", false},
      {"non-manifold-edge", [] { Soup s = sphere(); s.v.push_back({0, 0, 3}); s.f.push_back({s.f[20][0], s.f[20][1], long(s.v.size()) - 1}); return s; },
       Expect::Processed, "non-manifold edge", true},
      {"non-manifold-vertex", [] {
         // Two spheres that touch at one vertex: a's south pole is b's north.
         Soup a = sphere(), b = sphere({0, 0, -2});
         const long south = static_cast<long>(a.v.size()) - 1, off = static_cast<long>(a.v.size());
         for (auto& p : b.v) a.v.push_back(p);
         for (auto f : b.f) {
           for (long& i : f) i = i == 0 ? south : i + off;
           a.f.push_back(f);
         }
         return a;
       },
       Expect::Processed, "non-manifold vertex", true},
      {"big-polygon", [] {
         Soup s;
         const int n = 3000;
         for (int i = 0; i < n; ++i) s.v.push_back({std::cos(2 * M_PI * i / n), std::sin(2 * M_PI * i / n), 0});
         s.v.push_back({0, 0, 1});
         std::vector<long> cap;
         for (int i = 0; i < n; ++i) cap.push_back(n - 1 - i);
         s.f.push_back(cap);
         for (int i = 0; i < n; ++i) s.f.push_back({i, (i + 1) % n, n});  // a closed cone
         return s;
       },
       Expect::Processed, "a face of 3000 corners", true},
      {"open-and-in-pieces", [] {
         Soup a = sphere(), b = sphere({3, 0, 0});
         a.f.resize(a.f.size() - 16);  // the southern cap is gone
         const long off = static_cast<long>(a.v.size());
         for (auto& p : b.v) a.v.push_back(p);
         for (auto f : b.f) {
           for (long& i : f) i += off;
           a.f.push_back(f);
         }
         return a;
       },
       Expect::Processed, "boundary edges (open surface), 2 components", false},
  };
  return all;
}

// Input faces in a file of `soup` written as `format`.
size_t inputFaces(const Soup& soup, const Format& format) {
  return format.indexed ? soup.f.size() : triangles(soup).size();
}

size_t segLines(const fs::path& seg) { return static_cast<size_t>(lineCount(slurp(seg))); }

}  // namespace

class DefectCorpus : public ::testing::Test {
 protected:
  void SetUp() override {
    // One folder per test: ctest runs them side by side.
    dir = coseg::testing::tempDir(std::string("defects_") +
                                  ::testing::UnitTest::GetInstance()->current_test_info()->name());
    writeText(dir / "good.off", off(sphere()));
  }
  fs::path dir;
};

// Every defect in every format where it can occur, beside a good mesh.
TEST_F(DefectCorpus, EachDefectIsProcessedWithOneWarningOrRefusedWithOneLine) {
  int runs = 0;
  for (const Defect& defect : defects())
    for (const Format& format : kFormats) {
      if (defect.needsIndices && !format.indexed) continue;
      const Soup soup = defect.make();
      const std::string stem = std::string(defect.name) + "-" + format.name;
      const fs::path file = dir / (stem + format.ext), out = dir / ("out-" + stem);
      writeText(file, format.write(soup));
      const CliResult r = runCoseg("-q run " + (dir / "good.off").string() + " " + file.string() +
                                       " -k 2 --restarts 1 --iterations 2 --no-cache -o " + out.string(),
                                   dir);
      ++runs;
      SCOPED_TRACE(stem + ": " + r.err);
      if (defect.expect == Expect::Refused) {
        EXPECT_TRUE(r.status == 1 || r.status == 3) << r.status;
        EXPECT_EQ(lineCount(r.err), 1);
        EXPECT_NE(r.err.find(file.filename().string()), std::string::npos);
        EXPECT_NE(r.err.find(defect.message), std::string::npos);
        EXPECT_FALSE(fs::exists(out)) << "a refused run wrote output";
        continue;
      }
      EXPECT_EQ(r.status, 0);
      EXPECT_EQ(segLines(out / (stem + ".seg")), inputFaces(soup, format));
      EXPECT_EQ(segLines(out / "good.seg"), sphere().f.size());
      // Quiet runs print warnings only: one line for the defective file.
      const std::string expected = std::string(defect.message);
      if (expected.empty()) continue;
      EXPECT_EQ(lineCount(r.err), 1);
      EXPECT_NE(r.err.find("warning: " + file.string()), std::string::npos);
      EXPECT_NE(r.err.find(expected), std::string::npos);
    }
  EXPECT_GE(runs, 50);
}

// A declared count the file cannot hold is refused before anything is
// allocated for it: the error says so, at once.
TEST_F(DefectCorpus, DeclaredCountsBeyondTheFileAreRefused) {
  Soup small = sphere();
  std::string text = off(small);
  text.replace(text.find('\n') + 1, text.find(' ', 4) - text.find('\n') - 1, "150000000");
  writeText(dir / "lies.off", text);
  std::string ply = plyBinary(small);
  const std::string count = "element vertex " + std::to_string(small.v.size());
  ply.replace(ply.find(count), count.size(), "element vertex 2000000000");
  writeText(dir / "lies.ply", ply);
  for (const char* name : {"lies.off", "lies.ply"}) {
    const CliResult r = runCoseg("-q run " + (dir / "good.off").string() + " " + (dir / name).string() +
                                     " -k 2 -o " + (dir / "out").string(),
                                 dir);
    EXPECT_EQ(r.status, 3) << r.err;
    EXPECT_NE(r.err.find(name), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("more than its"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(dir / "out"));
  }
}

// Outputs are whole or absent: a re-run into a folder replaces the earlier
// run's files as a whole, leaves other files alone, and leaves no staging
// folder behind.
TEST_F(DefectCorpus, ARerunReplacesTheEarlierRunWhollyAndNothingElse) {
  for (int i = 0; i < 4; ++i) writeText(dir / ("s" + std::to_string(i) + ".off"), off(sphere({0, 0, 0.1 * i})));
  const fs::path out = dir / "out";
  const std::string tail = " -k 2 --restarts 1 --iterations 2 --no-cache -o " + out.string();
  CliResult r = runCoseg("-q run " + (dir / "s0.off").string() + " " + (dir / "s1.off").string() + " " +
                             (dir / "s2.off").string() + " " + (dir / "s3.off").string() + tail + " --obj",
                         dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(fs::exists(out / "s3.obj"));
  // A swap of the whole folder: a second run of two shapes leaves only its own.
  r = runCoseg("-q run " + (dir / "s0.off").string() + " " + (dir / "s1.off").string() + tail, dir);
  ASSERT_EQ(r.status, 0) << r.err;
  std::set<std::string> names;
  for (const auto& e : fs::directory_iterator(out)) names.insert(e.path().filename().string());
  EXPECT_EQ(names, (std::set<std::string>{"coseg.json", "model.coseg", "s0.ply", "s0.seg", "s1.ply", "s1.seg"}));
  // A folder with files of the user's: those stay, the old run goes.
  writeText(out / "notes.txt", "mine\n");
  fs::create_directories(out / "demo");
  r = runCoseg("-q run " + (dir / "s2.off").string() + " " + (dir / "s3.off").string() + tail, dir);
  ASSERT_EQ(r.status, 0) << r.err;
  names.clear();
  for (const auto& e : fs::directory_iterator(out)) names.insert(e.path().filename().string());
  EXPECT_EQ(names, (std::set<std::string>{"coseg.json", "demo", "model.coseg", "notes.txt", "s2.ply", "s2.seg", "s3.ply",
                                          "s3.seg"}));
  EXPECT_NE(slurp(out / "coseg.json").find("\"files\""), std::string::npos);
  for (const auto& e : fs::directory_iterator(dir))
    EXPECT_EQ(e.path().filename().string().find("coseg-staging"), std::string::npos) << e.path();
}

// The same family in other units gets the same labels.
TEST_F(DefectCorpus, TheSameFamilyAtOtherScalesGetsTheSameLabels) {
  std::vector<std::string> seg;
  for (double scale : {1e-20, 1.0, 1e20}) {
    const fs::path sub = dir / ("scale" + std::to_string(seg.size()));
    fs::create_directories(sub);
    std::string args;
    for (int i = 0; i < 3; ++i) {
      Soup s = sphere();
      for (size_t v = 0; v < s.v.size(); ++v) {
        s.v[v][2] *= 1 + 0.3 * i;                                   // stretched: an egg family
        if (s.v[v][2] > 0) s.v[v][0] *= 1 + 0.5 * s.v[v][2];        // with a wider top
        for (double& x : s.v[v]) x *= scale;
      }
      writeText(sub / ("egg" + std::to_string(i) + ".off"), off(s));
      args += " " + (sub / ("egg" + std::to_string(i) + ".off")).string();
    }
    const CliResult r = runCoseg("-q run" + args + " -k 2 --restarts 1 --no-cache -o " + (sub / "out").string(), dir);
    ASSERT_EQ(r.status, 0) << r.err;
    // The partition, with labels numbered in order of first appearance: the
    // numbering of the clusters is arbitrary.
    std::string all;
    std::map<char, char> order;
    for (int i = 0; i < 3; ++i)
      for (char c : slurp(sub / "out" / ("egg" + std::to_string(i) + ".seg")))
        all += c == '\n' ? c : order.emplace(c, static_cast<char>('0' + order.size())).first->second;
    seg.push_back(all);
  }
  EXPECT_EQ(seg[0], seg[1]);
  EXPECT_EQ(seg[2], seg[1]);
  EXPECT_NE(seg[1].find('1'), std::string::npos) << "two parts were found";
}

// A descriptor cache that cannot be written is a warning before the heavy
// work, and the run goes on without it.
TEST_F(DefectCorpus, AnUnusableCacheIsAWarningAndTheRunGoesOn) {
  writeText(dir / "other.off", off(sphere({0, 0, 0.5})));
  writeText(dir / "blocker", "a file where the cache folder should go\n");
  const CliResult r = runCoseg("-q run " + (dir / "good.off").string() + " " + (dir / "other.off").string() +
                                   " -k 2 --restarts 1 --iterations 2 --cache " + (dir / "blocker" / "cache").string() +
                                   " -o " + (dir / "out").string(),
                               dir);
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(lineCount(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("warning: the descriptor cache is not usable"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("blocker"), std::string::npos) << r.err;
  EXPECT_EQ(segLines(dir / "out" / "other.seg"), sphere().f.size());
}
