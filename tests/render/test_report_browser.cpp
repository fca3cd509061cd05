// SPDX-License-Identifier: GPL-3.0-or-later
// The report opened in headless Chromium from disk (file://): no console
// errors, the viewer starts, and its WebGL canvas shows the label colours.
// Skips when chromium or the npm-installed three.js is absent.
#include <gtest/gtest.h>

#include <array>

#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmissing-field-initializers"
#pragma GCC diagnostic ignored "-Wunused-function"
#define STB_IMAGE_IMPLEMENTATION
#define STB_IMAGE_STATIC
#include <stb/stb_image.h>
#pragma GCC diagnostic pop

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "coseg/render.hpp"
#include "coseg/report.hpp"
#include "common/test_data.hpp"
#include "render/test_meshes.hpp"

using namespace coseg;
using namespace coseg::testing;
namespace fs = std::filesystem;

namespace {

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string findChromium() {
  for (const char* p : {"/usr/bin/chromium", "/usr/bin/chromium-browser", "/usr/bin/google-chrome"})
    if (fs::exists(p)) return p;
  return "";
}

std::string threeJs() { return std::string(COSEG_BINARY_DIR) + "/report/node_modules/three/build/three.module.min.js"; }

// Runs headless Chromium on `url` with `mode` ("--dump-dom" or
// "--screenshot=<png>"); stdout to `out`, the browser log (console messages
// included) to `log`. Software WebGL through SwiftShader.
int runChromium(const std::string& chromium, const fs::path& work, const std::string& url, const std::string& mode,
                const fs::path& out, const fs::path& log, int virtualTimeMs = 15000) {
  static int run = 0;
  const fs::path profile = work / ("profile" + std::to_string(run++));
  const std::string cmd = "timeout 120 '" + chromium + "' --headless --no-sandbox --disable-gpu --disable-quic" +
                          " --no-first-run --disable-background-networking --disable-component-update" +
                          " --disable-sync --use-angle=swiftshader --enable-unsafe-swiftshader" +
                          " --enable-logging=stderr --v=0 --window-size=800,600 --virtual-time-budget=" +
                          std::to_string(virtualTimeMs) +
                          " --user-data-dir='" + profile.string() + "' " + mode + " '" + url + "' >'" +
                          out.string() + "' 2>'" + log.string() + "'";
  return std::system(cmd.c_str());
}

// Console lines that signal a problem: uncaught exceptions and errors logged
// by the page or three.js. SwiftShader's "GL Driver Message" performance
// notes are not the page's doing.
std::vector<std::string> consoleProblems(const std::string& log) {
  std::vector<std::string> bad;
  std::istringstream in(log);
  for (std::string line; std::getline(in, line);) {
    const bool console = line.find(":CONSOLE") != std::string::npos;
    if (line.find("Uncaught") != std::string::npos ||
        (console && line.find("GL Driver Message") == std::string::npos))
      bad.push_back(line);
  }
  return bad;
}

ReportData twoCubeReport(const Mesh& cubes, const fs::path& dir) {
  ReportData data;
  data.title = "browser test";
  data.clusters = 2;
  data.shapes.push_back({"cubes", &cubes, twoCubeLabels(0, 1), "cubes.png"});
  data.shapes.push_back({"swapped", &cubes, twoCubeLabels(1, 0), "swapped.png"});
  std::vector<Image> tiles;
  for (const auto& s : data.shapes) {
    RenderOptions o;
    o.width = o.height = 160;
    tiles.push_back(renderLabeledMesh(cubes, s.triangleLabels, o));
    writePng(tiles.back(), (dir / s.pngFile).string());
  }
  writePng(contactSheet(tiles, {"cubes", "swapped"}, 2), (dir / "sheet.png").string());
  data.contactSheetFile = "sheet.png";
  data.iterations = {{5.0, 0.3, 0.7}, {4.0, 0.1, 0.85}};
  data.options = {{"clusters", 2}};
  return data;
}

}  // namespace

TEST(ReportBrowser, ViewerRendersTheLabelColoursWithoutConsoleErrors) {
  const std::string chromium = findChromium();
  if (chromium.empty()) GTEST_SKIP() << "chromium is not installed (apt-get install chromium)";
  if (!fs::exists(threeJs())) GTEST_SKIP() << "three.js not installed: run npm ci --prefix report";
  const fs::path dir = tempDir("report_browser");
  const Mesh cubes = twoCubes();
  ReportOptions o;
  o.threeJsPath = threeJs();
  writeReport(twoCubeReport(cubes, dir), dir.string(), o);
  const std::string url = "file://" + fs::absolute(dir / "report.html").string();

  // The whole page: the viewer must reach its "ready" state, with a clean console.
  ASSERT_EQ(runChromium(chromium, dir, url, "--dump-dom", dir / "dom.html", dir / "dom.log"), 0)
      << slurp(dir / "dom.log");
  const std::string dom = slurp(dir / "dom.html");
  EXPECT_NE(dom.find("data-viewer=\"ready\""), std::string::npos) << "viewer did not start; log:\n"
                                                                   << slurp(dir / "dom.log");
  EXPECT_NE(dom.find("<canvas"), std::string::npos);
  for (const auto& line : consoleProblems(slurp(dir / "dom.log"))) ADD_FAILURE() << "console: " << line;

  // The full-window viewer (#viewer): the canvas fills the window below a
  // thin tool bar, so the screenshot's lower part is the canvas.
  const fs::path shot = dir / "viewer.png";
  // SwiftShader draws in Chromium's GPU process, which can fall behind the
  // page's virtual clock on a loaded machine and leave a blank frame in the
  // screenshot; a blank shot is taken again, with more virtual time each
  // time (15 to 75 s, up to 5 times), before the test calls the canvas blank.
  int w = 0, h = 0, ch = 0;
  const int y0 = 60;  // below the tool bar
  double variance = 0;
  std::array<long, 2> n{0, 0};
  for (int attempt = 0; attempt < 5 && variance <= 500.0; ++attempt) {
    ASSERT_EQ(runChromium(chromium, dir, url + "#viewer", "--screenshot=" + shot.string(), dir / "shot.out",
                          dir / "shot.log", 15000 * (attempt + 1)),
              0)
        << slurp(dir / "shot.log");
    for (const auto& line : consoleProblems(slurp(dir / "shot.log"))) ADD_FAILURE() << "console: " << line;
    unsigned char* px = stbi_load(shot.string().c_str(), &w, &h, &ch, 3);
    ASSERT_NE(px, nullptr) << "no screenshot";
    ASSERT_GT(h, 100);
    variance = pixelVariance(px, w, y0, h);
    const auto counts = hueCounts(px, w, y0, h);
    n = {static_cast<long>(counts[0]), static_cast<long>(counts[1])};
    stbi_image_free(px);
  }
  EXPECT_GT(variance, 500.0) << "the viewer's canvas is blank";
  const long area = long(w) * (h - y0);
  EXPECT_GT(n[0], area / 100) << "too few pixels of label 0's colour in the viewer";
  EXPECT_GT(n[1], area / 100) << "too few pixels of label 1's colour in the viewer";
}

TEST(ReportBrowser, StaticReportOpensCleanlyWithoutThreeJs) {
  const std::string chromium = findChromium();
  if (chromium.empty()) GTEST_SKIP() << "chromium is not installed (apt-get install chromium)";
  const fs::path dir = tempDir("report_browser_static");
  const Mesh cubes = twoCubes();
  ReportOptions o;
  o.threeJsPath = (dir / "absent.js").string();
  writeReport(twoCubeReport(cubes, dir), dir.string(), o);
  const std::string url = "file://" + fs::absolute(dir / "report.html").string();
  ASSERT_EQ(runChromium(chromium, dir, url, "--dump-dom", dir / "dom.html", dir / "dom.log"), 0);
  const std::string dom = slurp(dir / "dom.html");
  EXPECT_NE(dom.find("data-viewer=\"unavailable\""), std::string::npos);
  EXPECT_NE(dom.find("The 3D viewer is unavailable"), std::string::npos);
  for (const auto& line : consoleProblems(slurp(dir / "dom.log"))) ADD_FAILURE() << "console: " << line;
}
