// SPDX-License-Identifier: GPL-3.0-or-later
// The HTML report's static contents and embedded viewer data (no browser;
// see test_report_browser.cpp for the page running in Chromium).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "coseg/errors.hpp"
#include "coseg/report.hpp"
#include "common/test_data.hpp"
#include "render/test_meshes.hpp"

using namespace coseg;
using namespace coseg::testing;

namespace {

std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

size_t occurrences(const std::string& text, const std::string& what) {
  size_t n = 0;
  for (size_t p = text.find(what); p != std::string::npos; p = text.find(what, p + 1)) ++n;
  return n;
}

std::string threeJs() { return std::string(COSEG_BINARY_DIR) + "/report/node_modules/three/build/three.module.min.js"; }

// The JSON the page's viewer reads.
nlohmann::json viewerData(const std::string& html) {
  const std::string open = "<script type=\"application/json\" id=\"coseg-data\">";
  const size_t a = html.find(open);
  if (a == std::string::npos) return nullptr;
  const size_t b = html.find("</script>", a);
  return nlohmann::json::parse(html.substr(a + open.size(), b - a - open.size()));
}

// A (n+1) x (n+1) grid of the unit square, 2 n^2 triangles, labels by half.
Mesh grid(int n) {
  Eigen::MatrixXd V((n + 1) * (n + 1), 3);
  Eigen::MatrixXi F(2 * n * n, 3);
  for (int y = 0; y <= n; ++y)
    for (int x = 0; x <= n; ++x) V.row(y * (n + 1) + x) << double(x) / n, double(y) / n, 0.1 * std::sin(x * 0.3);
  int t = 0;
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {
      const int v = y * (n + 1) + x;
      F.row(t++) << v, v + 1, v + n + 2;
      F.row(t++) << v, v + n + 2, v + n + 1;
    }
  return makeMesh(V, F, "grid");
}

}  // namespace

TEST(Report, StaticPartsWithoutThreeJs) {
  const auto dir = tempDir("report_static");
  const Mesh cubes = twoCubes();
  // Cube 1 is all label 0; cube 2 has 2 of its 12 triangles (one face) labeled 2.
  Eigen::VectorXi labels = twoCubeLabels(0, 1);
  labels.segment(12, 2).setConstant(2);
  ReportData data;
  data.title = "Cubes <&> test";
  data.clusters = 3;
  data.shapes.push_back({"first<b>", &cubes, labels, "first.png"});
  data.shapes.push_back({"second", &cubes, twoCubeLabels(1, 1), ""});
  data.iterations = {{10.0, 0.2, NAN}, {8.0, 0.05, NAN}, {7.5, 0.0, NAN}};
  data.contactSheetFile = "sheet.png";
  data.options = {{"clusters", 3}, {"seed", 7}};
  ReportOptions o;
  o.threeJsPath = (dir / "absent.js").string();
  writeReport(data, dir.string(), o);

  const std::string html = slurp(dir / "report.html");
  EXPECT_NE(html.find("The 3D viewer is unavailable"), std::string::npos);
  EXPECT_NE(html.find("data-viewer=\"unavailable\""), std::string::npos);
  EXPECT_EQ(html.find("importmap"), std::string::npos);
  EXPECT_NE(html.find("<title>Cubes &lt;&amp;&gt; test</title>"), std::string::npos);
  EXPECT_NE(html.find("first&lt;b&gt;"), std::string::npos);
  EXPECT_EQ(html.find("first<b>"), std::string::npos);
  EXPECT_NE(html.find("src=\"sheet.png\""), std::string::npos);
  EXPECT_NE(html.find("src=\"first.png\""), std::string::npos);
  // Energy and changed area; no accuracy chart without ground truth.
  EXPECT_EQ(occurrences(html, "<svg class=\"chart\""), 2u);
  EXPECT_EQ(occurrences(html, "<circle"), 6u);
  // Areas: 4 cubes of 6 unit faces each. Label 0: 6 faces, label 1: 5 + 12,
  // label 2: 1 -> 25%, 70.8%, 4.2% of the set; shape 1 is 50 / 41.7 / 8.3 %.
  EXPECT_NE(html.find("25.0%"), std::string::npos);
  EXPECT_NE(html.find("70.8%"), std::string::npos);
  EXPECT_NE(html.find("4.2%"), std::string::npos);
  EXPECT_NE(html.find("41.7%"), std::string::npos);
  EXPECT_NE(html.find("8.3%"), std::string::npos);
  EXPECT_NE(html.find("&quot;seed&quot;: 7"), std::string::npos);
  // Written atomically: nothing else is left in the folder.
  int files = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir)) files += e.path().filename() != "report.html";
  EXPECT_EQ(files, 0);
}

TEST(Report, AccuracyChartAppearsWithGroundTruth) {
  const auto dir = tempDir("report_accuracy");
  const Mesh cubes = twoCubes();
  ReportData data;
  data.title = "acc";
  data.clusters = 2;
  data.shapes.push_back({"a", &cubes, twoCubeLabels(), ""});
  data.iterations = {{3.0, 0.1, 0.8}, {2.0, 0.01, 0.9}};
  ReportOptions o;
  o.threeJsPath = "/nonexistent/three.js";
  writeReport(data, dir.string(), o);
  const std::string html = slurp(dir / "report.html");
  EXPECT_EQ(occurrences(html, "<svg class=\"chart\""), 3u);
  EXPECT_NE(html.find("final accuracy 90.0%"), std::string::npos);
}

TEST(Report, TheLegendNamesThePartsWhereTheyHaveNames) {
  const auto dir = tempDir("report-names");
  const Mesh cubes = twoCubes();
  ReportData data;
  data.title = "names";
  data.clusters = 2;
  data.partNames = {"seat<", ""};
  data.shapes.push_back({"a", &cubes, twoCubeLabels(), ""});
  ReportOptions o;
  o.threeJsPath = "/nonexistent/three.js";
  writeReport(data, dir.string(), o);
  const std::string html = slurp(dir / "report.html");
  EXPECT_NE(html.find("<tr><td>0 seat&lt;</td>"), std::string::npos);
  EXPECT_NE(html.find("<tr><td>1</td>"), std::string::npos);
}

TEST(Report, EmbedsTheMeshesForTheViewer) {
  if (!std::filesystem::exists(threeJs())) GTEST_SKIP() << "three.js not installed: run npm ci --prefix report";
  const auto dir = tempDir("report_viewer");
  const Mesh cubes = twoCubes();
  ReportData data;
  data.title = "viewer";
  data.clusters = 2;
  data.shapes.push_back({"cubes", &cubes, twoCubeLabels(0, 1), ""});
  ReportOptions o;
  o.threeJsPath = threeJs();
  writeReport(data, dir.string(), o);
  const std::string html = slurp(dir / "report.html");
  EXPECT_NE(html.find("<script type=\"importmap\">{\"imports\":{\"three\":\"data:text/javascript;base64,"),
            std::string::npos);
  EXPECT_NE(html.find("data-viewer=\"loading\""), std::string::npos);
  const nlohmann::json j = viewerData(html);
  ASSERT_TRUE(j.is_object());
  ASSERT_EQ(j["shapes"].size(), 1u);
  const auto& s = j["shapes"][0];
  EXPECT_EQ(s["triangles"], 24);
  EXPECT_EQ(s["simplified"], false);
  EXPECT_EQ(s["indexBytes"], 2);
  // 16 vertices x 3 uint16, 24 x 3 uint16 indices, 24 int16 labels, in base64.
  EXPECT_EQ(s["positions"].get<std::string>().size(), size_t((16 * 6 + 2) / 3 * 4));
  EXPECT_EQ(s["indices"].get<std::string>().size(), size_t(24 * 6 / 3 * 4));
  EXPECT_EQ(s["labels"].get<std::string>().size(), size_t(24 * 2 / 3 * 4));
  EXPECT_EQ(j["palette"].size(), 2u);
  // The box spans 3 x 1 x 1.
  EXPECT_DOUBLE_EQ(s["size"][0].get<double>(), 3.0);
  EXPECT_DOUBLE_EQ(s["size"][1].get<double>(), 1.0);
}

TEST(Report, BigShapesAreSimplifiedForTheViewerOnly) {
  if (!std::filesystem::exists(threeJs())) GTEST_SKIP() << "three.js not installed: run npm ci --prefix report";
  const auto dir = tempDir("report_simplify");
  const Mesh big = grid(150);  // 45 000 triangles
  Eigen::VectorXi labels(big.F.rows());
  for (Eigen::Index t = 0; t < labels.size(); ++t) labels[t] = t < labels.size() / 2 ? 0 : 1;
  ReportData data;
  data.title = "big";
  data.clusters = 2;
  data.shapes.push_back({"a", &big, labels, ""});
  data.shapes.push_back({"b", &big, labels, ""});
  ReportOptions o;
  o.threeJsPath = threeJs();
  o.maxViewerTriangles = 10000;  // 5000 per shape
  writeReport(data, dir.string(), o);
  const std::string html = slurp(dir / "report.html");
  const nlohmann::json j = viewerData(html);
  for (const auto& s : j["shapes"]) {
    EXPECT_EQ(s["simplified"], true);
    EXPECT_EQ(s["fullTriangles"], 45000);
    EXPECT_LE(s["triangles"].get<int>(), 5000);
    EXPECT_GE(s["triangles"].get<int>(), 2500) << "the finest clustering under the cap keeps most of the budget";
  }
  // Areas still come from the full mesh: two equal halves.
  EXPECT_NE(html.find("50.0%"), std::string::npos);
}

TEST(Report, RejectsBadInput) {
  const auto dir = tempDir("report_bad");
  const Mesh cubes = twoCubes();
  ReportData data;
  data.title = "bad";
  data.clusters = 2;
  data.shapes.push_back({"a", &cubes, twoCubeLabels(0, 2), ""});
  EXPECT_THROW(writeReport(data, dir.string()), InvalidInput);  // label 2 with 2 clusters
  data.shapes[0].triangleLabels = Eigen::VectorXi::Zero(3);
  EXPECT_THROW(writeReport(data, dir.string()), InvalidInput);
  data.shapes[0].mesh = nullptr;
  EXPECT_THROW(writeReport(data, dir.string()), InvalidInput);
  data.shapes.clear();
  data.clusters = 0;
  EXPECT_THROW(writeReport(data, dir.string()), InvalidInput);
  EXPECT_FALSE(std::filesystem::exists(dir / "report.html"));
}
