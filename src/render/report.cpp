// SPDX-License-Identifier: GPL-3.0-or-later
// writeReport: one self-contained HTML page (static tables, inline SVG plots,
// and a three.js viewer whose library and meshes are embedded as base64).
#include "coseg/report.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <unordered_map>

#include "coseg/errors.hpp"
#include "coseg/labels.hpp"
#include "render/report_assets.hpp"
#include "render/view.hpp"
#include "coseg/render.hpp"

namespace coseg {

namespace fs = std::filesystem;

namespace {

std::string htmlEscape(const std::string& s) {
  std::string out;
  out.reserve(s.size());
  for (char c : s) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&#39;"; break;
      default: out += c;
    }
  }
  return out;
}

std::string fmtNumber(double v, const char* format = "%.4g") {
  if (!std::isfinite(v)) return "&ndash;";
  char buf[64];
  std::snprintf(buf, sizeof buf, format, v);
  return buf;
}

std::string percent(double fraction) { return fmtNumber(100.0 * fraction, "%.1f") + "%"; }

std::string cssColor(int label) {
  const auto c = labelColor(label);
  char buf[16];
  std::snprintf(buf, sizeof buf, "#%02x%02x%02x", c[0], c[1], c[2]);
  return buf;
}

std::string base64(const std::string& bytes) {
  static const char* table = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  size_t i = 0;
  for (; i + 2 < bytes.size(); i += 3) {
    const uint32_t v = (uint32_t(uint8_t(bytes[i])) << 16) | (uint32_t(uint8_t(bytes[i + 1])) << 8) |
                       uint32_t(uint8_t(bytes[i + 2]));
    out += table[(v >> 18) & 63];
    out += table[(v >> 12) & 63];
    out += table[(v >> 6) & 63];
    out += table[v & 63];
  }
  if (i + 1 == bytes.size()) {
    const uint32_t v = uint32_t(uint8_t(bytes[i])) << 16;
    out += table[(v >> 18) & 63];
    out += table[(v >> 12) & 63];
    out += "==";
  } else if (i + 2 == bytes.size()) {
    const uint32_t v = (uint32_t(uint8_t(bytes[i])) << 16) | (uint32_t(uint8_t(bytes[i + 1])) << 8);
    out += table[(v >> 18) & 63];
    out += table[(v >> 12) & 63];
    out += table[(v >> 6) & 63];
    out += '=';
  }
  return out;
}

// Little-endian byte packing, so the page can view the bytes as typed arrays
// (every browser platform is little-endian; we do not depend on the host's order).
template <typename T>
void putLE(std::string& out, T value) {
  using U = std::make_unsigned_t<T>;
  U u = static_cast<U>(value);
  for (size_t b = 0; b < sizeof(T); ++b) out += char((u >> (8 * b)) & 0xff);
}

/// A shape as the viewer receives it: possibly simplified.
struct ViewerMesh {
  std::vector<Eigen::Vector3d> vertices;
  std::vector<std::array<int, 3>> triangles;
  std::vector<int> labels;
  bool simplified = false;
};

/// Keeps the triangles of `mesh` whose three corners fall in distinct cells of
/// a grid of `resolution` cells along the longest bounding-box side (vertex
/// clustering, Rossignac & Borrel 1993); each cell becomes one vertex at the
/// mean of its vertices. Deterministic: cells are numbered in vertex order.
ViewerMesh clusterVertices(const Mesh& mesh, const Eigen::VectorXi& labels, int resolution, bool countOnly,
                           size_t* keptCount) {
  const Eigen::Vector3d lo = mesh.V.colwise().minCoeff().transpose();
  const Eigen::Vector3d hi = mesh.V.colwise().maxCoeff().transpose();
  const double longest = std::max((hi - lo).maxCoeff(), 1e-300);
  const double cell = longest / resolution;
  std::unordered_map<uint64_t, int> cellId;
  cellId.reserve(size_t(mesh.V.rows()));
  std::vector<int> vertexCell(size_t(mesh.V.rows()));
  for (Eigen::Index v = 0; v < mesh.V.rows(); ++v) {
    uint64_t key = 0;
    for (int k = 0; k < 3; ++k) {
      const auto q = uint64_t(std::min<double>(resolution - 1, std::floor((mesh.V(v, k) - lo[k]) / cell)));
      key = key * uint64_t(resolution + 1) + q;
    }
    auto it = cellId.emplace(key, int(cellId.size())).first;
    vertexCell[size_t(v)] = it->second;
  }
  ViewerMesh out;
  out.simplified = true;
  size_t kept = 0;
  for (Eigen::Index t = 0; t < mesh.F.rows(); ++t) {
    const int a = vertexCell[size_t(mesh.F(t, 0))], b = vertexCell[size_t(mesh.F(t, 1))],
              c = vertexCell[size_t(mesh.F(t, 2))];
    if (a == b || b == c || a == c) continue;
    ++kept;
    if (!countOnly) {
      out.triangles.push_back({a, b, c});
      out.labels.push_back(labels[t]);
    }
  }
  *keptCount = kept;
  if (countOnly) return out;
  std::vector<Eigen::Vector3d> sum(cellId.size(), Eigen::Vector3d::Zero());
  std::vector<int> count(cellId.size(), 0);
  for (Eigen::Index v = 0; v < mesh.V.rows(); ++v) {
    sum[size_t(vertexCell[size_t(v)])] += mesh.V.row(v).transpose();
    ++count[size_t(vertexCell[size_t(v)])];
  }
  out.vertices.resize(cellId.size());
  for (size_t i = 0; i < sum.size(); ++i) out.vertices[i] = sum[i] / double(std::max(1, count[i]));
  return out;
}

/// The mesh for the viewer with at most `budget` triangles: the full mesh if
/// it fits, else the finest vertex clustering that fits (binary search on
/// the grid resolution; the kept count grows with the resolution).
ViewerMesh viewerMesh(const Mesh& mesh, const Eigen::VectorXi& labels, int budget) {
  if (mesh.F.rows() <= budget) {
    ViewerMesh out;
    out.vertices.resize(size_t(mesh.V.rows()));
    for (Eigen::Index v = 0; v < mesh.V.rows(); ++v) out.vertices[size_t(v)] = mesh.V.row(v).transpose();
    for (Eigen::Index t = 0; t < mesh.F.rows(); ++t) {
      out.triangles.push_back({mesh.F(t, 0), mesh.F(t, 1), mesh.F(t, 2)});
      out.labels.push_back(labels[t]);
    }
    return out;
  }
  int lo = 1, hi = 1 << 16;  // resolution lo always fits (a single cell keeps nothing)
  while (hi - lo > 1) {
    const int mid = lo + (hi - lo) / 2;
    size_t kept = 0;
    clusterVertices(mesh, labels, mid, true, &kept);
    if (kept <= size_t(budget)) lo = mid; else hi = mid;
  }
  size_t kept = 0;
  return clusterVertices(mesh, labels, lo, false, &kept);
}

/// Compact JSON of one shape for the viewer: uint16 positions quantized to the
/// bounding box (1/65535 of its size is far below a pixel), uint16 or uint32
/// indices, int16 labels, and the automatic view of the PNG renders so that
/// the viewer starts where the pictures are.
nlohmann::json packShape(const ReportShape& shape, int budget) {
  const ViewerMesh vm = viewerMesh(*shape.mesh, shape.triangleLabels, budget);
  // Drop vertices no triangle uses, renumbering in first-use order.
  std::vector<int> newIndex(vm.vertices.size(), -1);
  std::vector<int> order;
  std::vector<std::array<int, 3>> tris = vm.triangles;
  for (auto& t : tris)
    for (int& v : t) {
      if (newIndex[size_t(v)] < 0) {
        newIndex[size_t(v)] = int(order.size());
        order.push_back(v);
      }
      v = newIndex[size_t(v)];
    }
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  for (int v : order) {
    lo = lo.cwiseMin(vm.vertices[size_t(v)]);
    hi = hi.cwiseMax(vm.vertices[size_t(v)]);
  }
  if (order.empty()) lo = hi = Eigen::Vector3d::Zero();
  Eigen::Vector3d size = hi - lo;
  for (int k = 0; k < 3; ++k)
    if (!(size[k] > 0)) size[k] = 1;
  std::string pos, idx, lab;
  for (int v : order)
    for (int k = 0; k < 3; ++k)
      putLE<uint16_t>(pos, uint16_t(std::lround((vm.vertices[size_t(v)][k] - lo[k]) / size[k] * 65535.0)));
  const bool wide = order.size() > 65535;
  for (const auto& t : tris)
    for (int v : t) {
      if (wide) putLE<uint32_t>(idx, uint32_t(v)); else putLE<uint16_t>(idx, uint16_t(v));
    }
  for (int l : vm.labels) putLE<int16_t>(lab, int16_t(std::clamp(l, -1, 32767)));

  const detail::ViewFrame view = detail::automaticView(*shape.mesh, RenderOptions{}.azimuthDegrees,
                                                       RenderOptions{}.elevationDegrees);
  auto vec = [](const Eigen::Vector3d& v) { return nlohmann::json::array({v.x(), v.y(), v.z()}); };
  nlohmann::json j;
  j["name"] = shape.name;
  j["triangles"] = tris.size();
  j["fullTriangles"] = shape.mesh->F.rows();
  j["simplified"] = vm.simplified;
  j["min"] = vec(lo);
  j["size"] = vec(size);
  j["positions"] = base64(pos);
  j["indexBytes"] = wide ? 4 : 2;
  j["indices"] = base64(idx);
  j["labels"] = base64(lab);
  j["view"] = {{"right", vec(view.right)}, {"up", vec(view.up)}, {"toViewer", vec(view.toViewer)},
               {"center", vec(view.center)}};
  return j;
}

void validate(const ReportData& data, const ReportOptions& options) {
  if (data.clusters < 1) throw InvalidInput("writeReport: clusters is " + std::to_string(data.clusters) + ", must be >= 1");
  if (options.maxViewerTriangles < 1 || options.maxViewerTrianglesPerShape < 1)
    throw InvalidInput("writeReport: maxViewerTriangles and maxViewerTrianglesPerShape must be >= 1");
  for (size_t i = 0; i < data.shapes.size(); ++i) {
    const ReportShape& s = data.shapes[i];
    const std::string who = "writeReport: shape " + std::to_string(i) + " '" + s.name + "'";
    if (!s.mesh) throw InvalidInput(who + " has no mesh");
    if (s.triangleLabels.size() != s.mesh->F.rows())
      throw InvalidInput(who + " has " + std::to_string(s.triangleLabels.size()) + " labels for " +
                         std::to_string(s.mesh->F.rows()) + " triangles");
    for (Eigen::Index t = 0; t < s.triangleLabels.size(); ++t)
      if (s.triangleLabels[t] >= data.clusters)
        throw InvalidInput(who + " triangle " + std::to_string(t) + " has label " +
                           std::to_string(s.triangleLabels[t]) + ", but there are " + std::to_string(data.clusters) +
                           " clusters");
  }
}

/// One small line chart as inline SVG; NaN values are gaps.
std::string svgChart(const std::string& title, const std::vector<double>& values, bool unitRange,
                     const std::string& color) {
  const double W = 320, H = 190, left = 56, right = 12, top = 26, bottom = 34;
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (double v : values)
    if (std::isfinite(v)) {
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
  if (unitRange) {
    lo = std::min(lo, 0.0);
    hi = std::max(hi, 1.0);
  }
  if (!(hi > lo)) {  // constant series: a band around it
    const double pad = std::abs(lo) > 0 ? 0.05 * std::abs(lo) : 1.0;
    lo -= pad;
    hi += pad;
  }
  const size_t n = values.size();
  auto X = [&](size_t i) { return left + (n > 1 ? double(i) / double(n - 1) : 0.5) * (W - left - right); };
  auto Y = [&](double v) { return top + (hi - v) / (hi - lo) * (H - top - bottom); };
  std::ostringstream s;
  s << "<svg class=\"chart\" viewBox=\"0 0 " << W << ' ' << H << "\" width=\"" << W << "\" height=\"" << H
    << "\" role=\"img\" aria-label=\"" << htmlEscape(title) << "\">";
  s << "<text x=\"" << left << "\" y=\"16\" class=\"ct\">" << htmlEscape(title) << "</text>";
  s << "<line x1=\"" << left << "\" y1=\"" << top << "\" x2=\"" << left << "\" y2=\"" << H - bottom
    << "\" class=\"ax\"/><line x1=\"" << left << "\" y1=\"" << H - bottom << "\" x2=\"" << W - right << "\" y2=\""
    << H - bottom << "\" class=\"ax\"/>";
  for (double v : {lo, 0.5 * (lo + hi), hi})
    s << "<text x=\"" << left - 4 << "\" y=\"" << Y(v) + 4 << "\" class=\"yt\">" << fmtNumber(v) << "</text>";
  const size_t step = std::max<size_t>(1, (n + 9) / 10);
  for (size_t i = 0; i < n; i += step)
    s << "<text x=\"" << X(i) << "\" y=\"" << H - bottom + 14 << "\" class=\"xt\">" << i + 1 << "</text>";
  s << "<text x=\"" << 0.5 * (left + W - right) << "\" y=\"" << H - 4 << "\" class=\"xt\">iteration</text>";
  std::string path;
  bool penDown = false;
  for (size_t i = 0; i < n; ++i) {
    if (!std::isfinite(values[i])) {
      penDown = false;
      continue;
    }
    path += (penDown ? " L" : " M") + fmtNumber(X(i), "%.1f") + ' ' + fmtNumber(Y(values[i]), "%.1f");
    penDown = true;
  }
  if (!path.empty())
    s << "<path d=\"" << path << "\" fill=\"none\" stroke=\"" << color << "\" stroke-width=\"2\"/>";
  for (size_t i = 0; i < n; ++i)
    if (std::isfinite(values[i]))
      s << "<circle cx=\"" << fmtNumber(X(i), "%.1f") << "\" cy=\"" << fmtNumber(Y(values[i]), "%.1f")
        << "\" r=\"3\" fill=\"" << color << "\"><title>" << i + 1 << ": " << fmtNumber(values[i], "%.6g")
        << "</title></circle>";
  s << "</svg>";
  return s.str();
}

/// JSON for embedding in a <script> element: no "</" can close it early.
std::string scriptSafe(const nlohmann::json& j) {
  std::string s = j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  std::string out;
  out.reserve(s.size());
  for (size_t i = 0; i < s.size(); ++i) {
    if (s[i] == '<' && i + 1 < s.size() && s[i + 1] == '/') {
      out += "<\\/";
      ++i;
    } else {
      out += s[i];
    }
  }
  return out;
}

std::string readFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return "";
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace

std::string findThreeJs(const ReportOptions& options) {
  auto usable = [](const fs::path& p) {
    std::error_code ec;
    return fs::is_regular_file(p, ec) && fs::file_size(p, ec) > 0;
  };
  if (!options.threeJsPath.empty()) return usable(options.threeJsPath) ? options.threeJsPath : "";
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    for (const fs::path& p : {exe.parent_path() / "three.module.min.js",
                              exe.parent_path() / ".." / "share" / "coseg" / "three.module.min.js"})
      if (usable(p)) return p.lexically_normal().string();
  }
#ifdef COSEG_THREE_JS
  if (usable(COSEG_THREE_JS)) return COSEG_THREE_JS;
#endif
  return "";
}

void writeReport(const ReportData& data, const std::string& outDir, const ReportOptions& options) {
  validate(data, options);
  const int K = data.clusters;

  // Areas per shape and label; the last column collects unlabeled faces.
  std::vector<std::vector<double>> shapeArea(data.shapes.size(), std::vector<double>(size_t(K) + 1, 0.0));
  std::vector<double> setArea(size_t(K) + 1, 0.0);
  double totalArea = 0;
  for (size_t i = 0; i < data.shapes.size(); ++i) {
    const Eigen::VectorXd area = triangleAreas(*data.shapes[i].mesh);
    for (Eigen::Index t = 0; t < area.size(); ++t) {
      const int l = data.shapes[i].triangleLabels[t];
      shapeArea[i][size_t(l >= 0 ? l : K)] += area[t];
    }
    for (size_t l = 0; l <= size_t(K); ++l) setArea[l] += shapeArea[i][l];
  }
  for (double a : setArea) totalArea += a;
  const bool anyUnlabeled = setArea[size_t(K)] > 0;
  auto share = [](double part, double whole) { return whole > 0 ? part / whole : 0.0; };

  std::ostringstream h;
  h << "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
    << "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">"
    << "<title>" << htmlEscape(data.title) << "</title>\n<style>" << detail::kReportCss << "</style>\n";

  const std::string threePath = findThreeJs(options);
  const std::string threeSource = threePath.empty() ? "" : readFile(threePath);
  const bool viewer = !threeSource.empty() && !data.shapes.empty();
  if (viewer)
    h << "<script type=\"importmap\">{\"imports\":{\"three\":\"data:text/javascript;base64," << base64(threeSource)
      << "\"}}</script>\n";
  h << "<script>" << detail::kReportBootJs << "</script>\n";
  h << "</head><body data-viewer=\"" << (viewer ? "loading" : "unavailable") << "\">\n";

  // Header and summary.
  size_t faces = 0, triangles = 0;
  for (const auto& s : data.shapes) {
    faces += size_t(s.mesh->inputFaceCount);
    triangles += size_t(s.mesh->F.rows());
  }
  h << "<header><h1>" << htmlEscape(data.title) << "</h1><p class=\"summary\">" << data.shapes.size()
    << " shapes, " << faces << " faces (" << triangles << " triangles), " << K << " clusters, "
    << data.iterations.size() << " iterations";
  if (!data.iterations.empty() && std::isfinite(data.iterations.back().accuracy))
    h << ", final accuracy " << percent(data.iterations.back().accuracy);
  h << ".</p></header>\n";

  // Contact sheet.
  if (!data.contactSheetFile.empty())
    h << "<section id=\"sheet\"><h2>Contact sheet</h2><img class=\"sheet\" src=\"" << htmlEscape(data.contactSheetFile)
      << "\" alt=\"contact sheet of all shapes\"></section>\n";

  // Legend.
  h << "<section id=\"legend\"><h2>Clusters</h2><table class=\"legend\"><tr><th>cluster</th><th>colour</th>"
    << "<th>share of total area</th></tr>";
  for (int l = 0; l <= K; ++l) {
    if (l == K && !anyUnlabeled) break;
    const double f = share(setArea[size_t(l)], totalArea);
    const std::string name = l < static_cast<int>(data.partNames.size()) && !data.partNames[size_t(l)].empty()
                                 ? std::to_string(l) + " " + htmlEscape(data.partNames[size_t(l)])
                                 : std::to_string(l);
    h << "<tr><td>" << (l < K ? name : std::string("unlabeled")) << "</td><td><span class=\"sw\" style=\"background:"
      << cssColor(l < K ? l : -1) << "\"></span></td><td><span class=\"bar\" style=\"width:" << fmtNumber(200 * f, "%.1f")
      << "px;background:" << cssColor(l < K ? l : -1) << "\"></span> " << percent(f) << "</td></tr>";
  }
  h << "</table></section>\n";

  // Iteration plots.
  if (!data.iterations.empty()) {
    std::vector<double> energy, changed, accuracy;
    bool anyAccuracy = false;
    for (const auto& it : data.iterations) {
      energy.push_back(it.energy);
      changed.push_back(it.changedArea);
      accuracy.push_back(it.accuracy);
      anyAccuracy = anyAccuracy || std::isfinite(it.accuracy);
    }
    h << "<section id=\"iterations\"><h2>Iterations</h2><div class=\"charts\">"
      << svgChart("Energy (Eq. 5, whole set)", energy, false, "#1f77b4")
      << svgChart("Changed area (fraction)", changed, false, "#ff7f0e");
    if (anyAccuracy) h << svgChart("Accuracy vs. ground truth", accuracy, true, "#2ca02c");
    h << "</div></section>\n";
  }

  // Viewer.
  h << "<section id=\"viewer-section\"><h2>3D viewer <a class=\"small\" href=\"#viewer\">full window</a></h2>";
  if (viewer) {
    h << "<div class=\"vbar\"><button id=\"prev\" type=\"button\">&larr;</button><select id=\"pick\"></select>"
      << "<button id=\"next\" type=\"button\">&rarr;</button><span id=\"vinfo\"></span>"
      << "<a class=\"small\" href=\"#\" id=\"exitfull\">back to report</a></div>"
      << "<div id=\"viewer\"><p class=\"msg\">Loading the 3D viewer&hellip;</p></div>"
      << "<p class=\"small\">Drag to turn the shape, wheel to zoom, double-click to reset.</p>";
  } else {
    h << "<div id=\"viewer\"><p class=\"msg\">The 3D viewer is unavailable: "
      << (data.shapes.empty() ? std::string("there are no shapes.")
                              : "three.js was not found when this report was written (install it with "
                                "<code>npm ci --prefix report</code>, or pass its path).")
      << "</p></div>";
  }
  h << "</section>\n";

  // Per-shape table.
  h << "<section id=\"shapes\"><h2>Shapes</h2><table class=\"shapes\"><tr><th></th><th>name</th><th>faces</th>";
  for (int l = 0; l < K; ++l)
    h << "<th><span class=\"sw\" style=\"background:" << cssColor(l) << "\"></span> " << l << "</th>";
  if (anyUnlabeled) h << "<th>unlabeled</th>";
  h << "</tr>";
  for (size_t i = 0; i < data.shapes.size(); ++i) {
    const auto& s = data.shapes[i];
    double area = 0;
    for (double a : shapeArea[i]) area += a;
    h << "<tr><td>";
    if (!s.pngFile.empty()) h << "<img class=\"thumb\" src=\"" << htmlEscape(s.pngFile) << "\" alt=\"\" loading=\"lazy\">";
    h << "</td><td>" << htmlEscape(s.name) << "</td><td class=\"num\">" << s.mesh->inputFaceCount << "</td>";
    for (int l = 0; l <= K; ++l) {
      if (l == K && !anyUnlabeled) break;
      const double f = share(shapeArea[i][size_t(l)], area);
      h << "<td class=\"num" << (f == 0 ? " zero" : "") << "\">" << percent(f) << "</td>";
    }
    h << "</tr>";
  }
  h << "</table></section>\n";

  // Options.
  if (!data.options.is_null())
    h << "<section id=\"options\"><h2>Options</h2><pre>"
      << htmlEscape(data.options.dump(2, ' ', false, nlohmann::json::error_handler_t::replace)) << "</pre></section>\n";

  if (viewer) {
    const int perShape = std::max(
        1, std::min(options.maxViewerTrianglesPerShape, options.maxViewerTriangles / int(data.shapes.size())));
    nlohmann::json payload;
    payload["palette"] = nlohmann::json::array();
    for (int l = 0; l < K; ++l) {
      const auto c = labelColor(l);
      payload["palette"].push_back({c[0], c[1], c[2]});
    }
    const auto grey = labelColor(-1);
    payload["unlabeled"] = {grey[0], grey[1], grey[2]};
    payload["shapes"] = nlohmann::json::array();
    for (const auto& s : data.shapes) payload["shapes"].push_back(packShape(s, perShape));
    h << "<script type=\"application/json\" id=\"coseg-data\">" << scriptSafe(payload) << "</script>\n"
      << "<script type=\"module\">" << detail::kReportViewerJs << "</script>\n";
  }
  h << "<footer>Written by coseg.</footer></body></html>\n";

  std::error_code ec;
  fs::create_directories(outDir, ec);
  if (ec) throw IoError(outDir + ": cannot create the report folder (" + ec.message() + ")");
  writeFileAtomically((fs::path(outDir) / "report.html").string(), h.str());
}

}  // namespace coseg
