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

// Runs headless Chromium on `url` with `mode` (flags ending in
// "--dump-dom"); stdout to `out`, the browser log (console messages
// included) to `log`. Software WebGL through SwiftShader.
int runChromium(const std::string& chromium, const fs::path& work, const std::string& url, const std::string& mode,
                const fs::path& out, const fs::path& log) {
  static int run = 0;
  const fs::path profile = work / ("profile" + std::to_string(run++));
  const std::string cmd = "timeout 120 '" + chromium + "' --headless --no-sandbox --disable-gpu --disable-quic" +
                          " --no-first-run --disable-background-networking --disable-component-update" +
                          " --disable-sync --use-angle=swiftshader --enable-unsafe-swiftshader" +
                          " --enable-logging=stderr --v=0 --window-size=800,600 --virtual-time-budget=15000" +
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

// A page that frames `target` (800 x 600), waits until its viewer is ready
// and writes "<pre id=canvas>data:image/png;base64,...</pre>" with the
// canvas's pixels. Needs --allow-file-access-from-files to reach the frame.
void writeHarness(const fs::path& file, const std::string& target) {
  std::ofstream(file) << R"(<!doctype html><html><body style="margin:0">
<iframe id="f" src=")" << target << R"(" style="width:800px;height:600px;border:0"></iframe>
<pre id="canvas"></pre>
<script>
function poll() {
  const doc = document.getElementById("f").contentDocument;
  if (!doc || !doc.body || doc.body.dataset.viewer !== "ready") { setTimeout(poll, 50); return; }
  const c = doc.querySelector("canvas");
  requestAnimationFrame(() => { document.getElementById("canvas").textContent = c.toDataURL("image/png"); });
}
poll();
</script></body></html>
)";
}

// The PNG bytes of the harness's data URL in `dom`; empty when it has none.
std::string canvasPng(const std::string& dom) {
  const std::string tag = "data:image/png;base64,";
  const auto at = dom.find(tag);
  if (at == std::string::npos) return "";
  std::string out;
  unsigned bits = 0;
  int nbits = 0;
  for (std::size_t i = at + tag.size(); i < dom.size(); ++i) {
    const char c = dom[i];
    int v = -1;
    if (c >= 'A' && c <= 'Z') v = c - 'A';
    else if (c >= 'a' && c <= 'z') v = c - 'a' + 26;
    else if (c >= '0' && c <= '9') v = c - '0' + 52;
    else if (c == '+') v = 62;
    else if (c == '/') v = 63;
    else break;  // '=' padding or the end of the element
    bits = (bits << 6) | static_cast<unsigned>(v);
    nbits += 6;
    if (nbits >= 8) {
      nbits -= 8;
      out.push_back(static_cast<char>((bits >> nbits) & 0xff));
    }
  }
  return out;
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

  // The full-window viewer (#viewer), read back from its WebGL drawing
  // buffer: a harness page holds the report in a frame, waits for the viewer
  // to be ready and writes the canvas as a PNG data URL into its own DOM.
  // A screenshot would depend on when the compositor last took a frame.
  writeHarness(dir / "harness.html", "report.html#viewer");
  ASSERT_EQ(runChromium(chromium, dir, "file://" + fs::absolute(dir / "harness.html").string(),
                        "--allow-file-access-from-files --dump-dom", dir / "canvas.html", dir / "canvas.log"),
            0)
      << slurp(dir / "canvas.log");
  for (const auto& line : consoleProblems(slurp(dir / "canvas.log"))) ADD_FAILURE() << "console: " << line;
  const std::string png = canvasPng(slurp(dir / "canvas.html"));
  ASSERT_FALSE(png.empty()) << "the harness got no canvas; log:\n" << slurp(dir / "canvas.log");
  int w = 0, h = 0, ch = 0;
  unsigned char* px = stbi_load_from_memory(reinterpret_cast<const unsigned char*>(png.data()),
                                            static_cast<int>(png.size()), &w, &h, &ch, 3);
  ASSERT_NE(px, nullptr) << "the canvas data URL is not a PNG";
  ASSERT_GT(w, 100);
  ASSERT_GT(h, 100);
  const double variance = pixelVariance(px, w, 0, h);
  const auto counts = hueCounts(px, w, 0, h);
  stbi_image_free(px);
  EXPECT_GT(variance, 500.0) << "the viewer's canvas is blank";
  const long area = long(w) * h;
  EXPECT_GT(static_cast<long>(counts[0]), area / 100) << "too few pixels of label 0's colour in the viewer";
  EXPECT_GT(static_cast<long>(counts[1]), area / 100) << "too few pixels of label 1's colour in the viewer";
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
