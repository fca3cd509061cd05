// SPDX-License-Identifier: GPL-3.0-or-later
// The software rasterizer behind renderLabeledMesh, PNG output and the contact
// sheet. Rasterization is sequential and in triangle order, so that depth
// ties always go the same way and an image depends on its inputs only.
#include "coseg/render.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

#include "coseg/errors.hpp"
#include "coseg/labels.hpp"
#include "render/text.hpp"
#include "render/view.hpp"


namespace coseg {

namespace {

constexpr double kPi = 3.14159265358979323846;

void checkImage(const Image& image, const std::string& what) {
  if (image.width <= 0 || image.height <= 0)
    throw InvalidInput(what + " has size " + std::to_string(image.width) + "x" + std::to_string(image.height) +
                       "; both must be positive");
  const size_t expected = size_t(3) * size_t(image.width) * size_t(image.height);
  if (image.rgb.size() != expected)
    throw InvalidInput(what + " has " + std::to_string(image.rgb.size()) + " bytes of RGB data, " +
                       std::to_string(image.width) + "x" + std::to_string(image.height) + " needs " +
                       std::to_string(expected));
}

void validate(const Mesh& mesh, const Eigen::VectorXi& labels, const RenderOptions& o) {
  const std::string who = "renderLabeledMesh(" + mesh.source + "): ";
  if (mesh.F.rows() == 0) throw InvalidInput(who + "the mesh has no triangles");
  if (labels.size() != mesh.F.rows())
    throw InvalidInput(who + std::to_string(labels.size()) + " labels for " + std::to_string(mesh.F.rows()) +
                       " triangles");
  if (o.width < 1 || o.width > 16384 || o.height < 1 || o.height > 16384)
    throw InvalidInput(who + "image size " + std::to_string(o.width) + "x" + std::to_string(o.height) +
                       " is outside 1..16384");
  if (o.supersample < 1 || o.supersample > 8)
    throw InvalidInput(who + "supersample " + std::to_string(o.supersample) + " is outside 1..8");
  const double samples = double(o.width) * o.height * o.supersample * o.supersample;
  if (samples > double(1 << 28))
    throw InvalidInput(who + "image size x supersample^2 = " + std::to_string(samples) +
                       " samples is too large (limit 2^28)");
  if (!(o.ambient >= 0) || !(o.diffuse >= 0) || !std::isfinite(o.ambient) || !std::isfinite(o.diffuse))
    throw InvalidInput(who + "ambient and diffuse must be finite and >= 0");
  const double l2 = o.lightDirection[0] * o.lightDirection[0] + o.lightDirection[1] * o.lightDirection[1] +
                    o.lightDirection[2] * o.lightDirection[2];
  if (!(l2 > 0) || !std::isfinite(l2)) throw InvalidInput(who + "lightDirection must be finite and non-zero");
  if (!(o.margin >= 0 && o.margin < 0.5)) throw InvalidInput(who + "margin must be in [0, 0.5)");
  if (!std::isfinite(o.azimuthDegrees) || !std::isfinite(o.elevationDegrees))
    throw InvalidInput(who + "azimuthDegrees and elevationDegrees must be finite");
}

}  // namespace

namespace detail {

ViewFrame automaticView(const Mesh& mesh, double azimuthDegrees, double elevationDegrees) {
  // Second moments of the surface itself (uniform density over the area):
  // unlike vertex positions they do not depend on how finely each region is
  // tessellated. A triangle's exact moments: E[x] = s / 3 and
  // E[x x^T] = (a a^T + b b^T + c c^T + s s^T) / 12, with s = a + b + c.
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  Eigen::Matrix3d second = Eigen::Matrix3d::Zero();
  double total = 0;
  for (Eigen::Index t = 0; t < mesh.F.rows(); ++t) {
    const Eigen::Vector3d a = mesh.V.row(mesh.F(t, 0)).transpose();
    const Eigen::Vector3d b = mesh.V.row(mesh.F(t, 1)).transpose();
    const Eigen::Vector3d c = mesh.V.row(mesh.F(t, 2)).transpose();
    const double area = 0.5 * (b - a).cross(c - a).norm();
    const Eigen::Vector3d sum = a + b + c;
    mean += area * sum / 3.0;
    second += area / 12.0 *
              (a * a.transpose() + b * b.transpose() + c * c.transpose() + sum * sum.transpose());
    total += area;
  }
  if (!(total > 0)) {  // all triangles degenerate: fall back to the vertices
    mean.setZero();
    second.setZero();
    for (Eigen::Index v = 0; v < mesh.V.rows(); ++v) {
      const Eigen::Vector3d p = mesh.V.row(v).transpose();
      mean += p;
      second += p * p.transpose();
    }
    total = double(std::max<Eigen::Index>(1, mesh.V.rows()));
  }
  mean /= total;
  const Eigen::Matrix3d cov = second / total - mean * mean.transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
  // Eigenvalues ascending: column 0 is the axis of least variance.
  const Eigen::Vector3d lambda = eig.eigenvalues().cwiseMax(0.0);
  Eigen::Vector3d least = eig.eigenvectors().col(0);
  Eigen::Vector3d middle = eig.eigenvectors().col(1);
  const Eigen::Vector3d largest = eig.eigenvectors().col(2);
  // Near-equal variances (within 10%) leave the axes free to turn within their
  // plane, and the eigensolver's pick is arbitrary (two cubes side by side:
  // Y and Z tie). Break such ties towards world +Y, so that symmetric shapes
  // still stand upright.
  auto towardsY = [](const Eigen::Vector3d& a, const Eigen::Vector3d& b) -> Eigen::Vector3d {
    const Eigen::Vector3d y = Eigen::Vector3d::UnitY();
    const Eigen::Vector3d p = y.dot(a) * a + y.dot(b) * b;
    return p.norm() > 0.1 ? Eigen::Vector3d(p.normalized()) : a;
  };
  const bool upperTie = lambda[2] - lambda[1] <= 0.1 * lambda[2];
  const bool lowerTie = lambda[1] - lambda[0] <= 0.1 * lambda[1];
  Eigen::Vector3d up;
  if (upperTie && lowerTie) {  // no preferred axes at all (a sphere, a cube)
    up = Eigen::Vector3d::UnitY();
    least = Eigen::Vector3d::UnitZ();
  } else if (upperTie) {
    up = towardsY(largest, middle);
  } else {
    if (lowerTie) {
      middle = towardsY(middle, least);
      least = largest.cross(middle).normalized();
    }
    // Up: the large axis closer to world +Y.
    up = std::abs(largest.y()) >= std::abs(middle.y()) ? largest : middle;
  }
  // Signs fixed so that the view does not flip with the eigensolver's
  // arbitrary signs.
  auto signOf = [](const Eigen::Vector3d& v, int preferred) {
    if (std::abs(v[preferred]) > 1e-9) return v[preferred] > 0 ? 1.0 : -1.0;
    Eigen::Index k;
    v.cwiseAbs().maxCoeff(&k);
    return v[k] > 0 ? 1.0 : -1.0;
  };
  up *= signOf(up, 1);
  // Camera on the +Z side of the least-variance axis (PSB shapes tend to face +Z).
  least -= least.dot(up) * up;  // exact orthogonality despite rounding
  least.normalize();
  Eigen::Vector3d toViewer = least * signOf(least, 2);
  Eigen::Vector3d right = up.cross(toViewer).normalized();

  const double az = azimuthDegrees * kPi / 180.0, el = elevationDegrees * kPi / 180.0;
  const Eigen::Vector3d tv1 = std::cos(az) * toViewer + std::sin(az) * right;
  const Eigen::Vector3d right1 = std::cos(az) * right - std::sin(az) * toViewer;
  const Eigen::Vector3d tv2 = std::cos(el) * tv1 + std::sin(el) * up;
  const Eigen::Vector3d up2 = std::cos(el) * up - std::sin(el) * tv1;

  ViewFrame frame;
  frame.right = right1;
  frame.up = up2;
  frame.toViewer = tv2;
  frame.center = mean;
  return frame;
}

}  // namespace detail

Image renderLabeledMesh(const Mesh& mesh, const Eigen::VectorXi& triangleLabels, const RenderOptions& options) {
  requireGeometry(mesh, "renderLabeledMesh");
  validate(mesh, triangleLabels, options);
  const detail::ViewFrame view = detail::automaticView(mesh, options.azimuthDegrees, options.elevationDegrees);
  const int s = options.supersample;
  const int W = options.width * s, H = options.height * s;

  // Project the vertices used by triangles (stray vertices do not count for the fit).
  const Eigen::Index nv = mesh.V.rows();
  Eigen::MatrixXd P(nv, 3);  // screen x, screen y, depth (larger = closer)
  for (Eigen::Index v = 0; v < nv; ++v) {
    const Eigen::Vector3d p = mesh.V.row(v).transpose() - view.center;
    P(v, 0) = p.dot(view.right);
    P(v, 1) = p.dot(view.up);
    P(v, 2) = p.dot(view.toViewer);
  }
  double xmin = std::numeric_limits<double>::infinity(), xmax = -xmin, ymin = xmin, ymax = -xmin;
  for (Eigen::Index t = 0; t < mesh.F.rows(); ++t)
    for (int k = 0; k < 3; ++k) {
      const auto v = mesh.F(t, k);
      xmin = std::min(xmin, P(v, 0));
      xmax = std::max(xmax, P(v, 0));
      ymin = std::min(ymin, P(v, 1));
      ymax = std::max(ymax, P(v, 1));
    }
  // Orthographic fit: uniform scale so the extent fills the image inside the margin.
  const double marginPx = options.margin * std::min(W, H);
  const double availW = W - 2 * marginPx, availH = H - 2 * marginPx;
  const double dx = xmax - xmin, dy = ymax - ymin;
  double scale = 1.0;
  if (dx > 0 || dy > 0)
    scale = std::min(dx > 0 ? availW / dx : std::numeric_limits<double>::infinity(),
                     dy > 0 ? availH / dy : std::numeric_limits<double>::infinity());
  const double cx = 0.5 * (xmin + xmax), cy = 0.5 * (ymin + ymax);
  for (Eigen::Index v = 0; v < nv; ++v) {
    P(v, 0) = 0.5 * W + (P(v, 0) - cx) * scale;
    P(v, 1) = 0.5 * H - (P(v, 1) - cy) * scale;
  }

  std::vector<float> depth(size_t(W) * H, -std::numeric_limits<float>::infinity());
  std::vector<int32_t> owner(size_t(W) * H, -1);
  for (Eigen::Index t = 0; t < mesh.F.rows(); ++t) {
    const int i0 = mesh.F(t, 0), i1 = mesh.F(t, 1), i2 = mesh.F(t, 2);
    const double x0 = P(i0, 0), y0 = P(i0, 1), x1 = P(i1, 0), y1 = P(i1, 1), x2 = P(i2, 0), y2 = P(i2, 1);
    const double area = (x1 - x0) * (y2 - y0) - (x2 - x0) * (y1 - y0);
    if (!(std::abs(area) > 1e-12)) continue;  // degenerate or edge-on: covers no sample
    const double inv = 1.0 / area;
    const int bx0 = std::max(0, int(std::floor(std::min({x0, x1, x2}))));
    const int bx1 = std::min(W - 1, int(std::ceil(std::max({x0, x1, x2}))));
    const int by0 = std::max(0, int(std::floor(std::min({y0, y1, y2}))));
    const int by1 = std::min(H - 1, int(std::ceil(std::max({y0, y1, y2}))));
    const double z0 = P(i0, 2), z1 = P(i1, 2), z2 = P(i2, 2);
    for (int py = by0; py <= by1; ++py) {
      const double sy = py + 0.5;
      for (int px = bx0; px <= bx1; ++px) {
        const double sx = px + 0.5;
        // Barycentric weights from edge functions, normalized by the signed
        // area so that both windings are drawn (two-sided rendering).
        const double w0 = ((x1 - sx) * (y2 - sy) - (x2 - sx) * (y1 - sy)) * inv;
        const double w1 = ((x2 - sx) * (y0 - sy) - (x0 - sx) * (y2 - sy)) * inv;
        const double w2 = 1.0 - w0 - w1;
        if (w0 < 0 || w1 < 0 || w2 < 0) continue;
        const float z = float(w0 * z0 + w1 * z1 + w2 * z2);
        const size_t idx = size_t(py) * W + px;
        if (z > depth[idx]) {  // strict: on a tie the earlier triangle stays
          depth[idx] = z;
          owner[idx] = int32_t(t);
        }
      }
    }
  }

  // Flat colour of each triangle: palette colour x Lambert factor.
  Eigen::Vector3d light = options.lightDirection[0] * view.right + options.lightDirection[1] * view.up +
                          options.lightDirection[2] * view.toViewer;
  light.normalize();
  std::vector<std::array<unsigned char, 3>> faceColor(size_t(mesh.F.rows()));
  for (Eigen::Index t = 0; t < mesh.F.rows(); ++t) {
    const Eigen::Vector3d a = mesh.V.row(mesh.F(t, 0)).transpose();
    const Eigen::Vector3d b = mesh.V.row(mesh.F(t, 1)).transpose();
    const Eigen::Vector3d c = mesh.V.row(mesh.F(t, 2)).transpose();
    const Eigen::Vector3d n = (b - a).cross(c - a);
    const double len = n.norm();
    const double lambert = len > 0 ? std::abs(n.dot(light)) / len : 0.0;
    const double k = std::min(1.0, options.ambient + options.diffuse * lambert);
    const auto base = labelColor(triangleLabels[t]);
    for (int ch = 0; ch < 3; ++ch) faceColor[size_t(t)][ch] = (unsigned char)std::lround(base[ch] * k);
  }

  // Box filter down to the output size.
  Image image;
  image.width = options.width;
  image.height = options.height;
  image.rgb.resize(size_t(3) * image.width * image.height);
  const int n = s * s;
  for (int y = 0; y < image.height; ++y)
    for (int x = 0; x < image.width; ++x) {
      int sum[3] = {0, 0, 0};
      for (int sy = 0; sy < s; ++sy)
        for (int sx = 0; sx < s; ++sx) {
          const int32_t t = owner[size_t(y * s + sy) * W + (x * s + sx)];
          const unsigned char* c = t >= 0 ? faceColor[size_t(t)].data() : options.background.data();
          sum[0] += c[0];
          sum[1] += c[1];
          sum[2] += c[2];
        }
      unsigned char* out = &image.rgb[(size_t(y) * image.width + x) * 3];
      for (int ch = 0; ch < 3; ++ch) out[ch] = (unsigned char)((sum[ch] + n / 2) / n);
    }
  return image;
}

void writePng(const Image& image, const std::string& path) {
  checkImage(image, path);
  writeFileAtomically(path, encodePng(image));
}

Image contactSheet(const std::vector<Image>& tiles, const std::vector<std::string>& captions, int clusters) {
  if (tiles.empty()) throw InvalidInput("contactSheet: no tiles");
  if (!captions.empty() && captions.size() != tiles.size())
    throw InvalidInput("contactSheet: " + std::to_string(captions.size()) + " captions for " +
                       std::to_string(tiles.size()) + " tiles");
  if (clusters < 0) throw InvalidInput("contactSheet: clusters is " + std::to_string(clusters) + ", must be >= 0");
  int tileW = 0, tileH = 0;
  for (size_t i = 0; i < tiles.size(); ++i) {
    checkImage(tiles[i], "contactSheet tile " + std::to_string(i));
    tileW = std::max(tileW, tiles[i].width);
    tileH = std::max(tileH, tiles[i].height);
  }
  const int textScale = 2;
  const int pad = 8;
  const int lineH = detail::textHeight(textScale);
  const int captionH = captions.empty() ? 0 : lineH + pad;
  const int n = int(tiles.size());
  const int cols = int(std::ceil(std::sqrt(double(n))));
  const int rows = (n + cols - 1) / cols;
  const int cellW = tileW + pad, cellH = tileH + captionH + pad;
  const int sheetW = cols * cellW + pad;

  // Legend items: a swatch and its number, wrapped to the sheet width.
  const int swatch = std::max(lineH, 16);
  std::vector<std::pair<int, int>> itemPos;  // x, y within the legend strip
  int legendH = 0;
  if (clusters > 0) {
    const std::string head = "clusters:";
    int x = pad + detail::textWidth(head, textScale) + pad, y = pad;
    for (int c = 0; c < clusters; ++c) {
      const int itemW = swatch + 4 + detail::textWidth(std::to_string(c), textScale) + 2 * pad;
      if (x + itemW > sheetW && x > pad) {
        x = pad;
        y += swatch + pad;
      }
      itemPos.emplace_back(x, y);
      x += itemW;
    }
    legendH = y + swatch + pad;
  }

  Image sheet;
  sheet.width = sheetW;
  sheet.height = rows * cellH + pad + legendH;
  sheet.rgb.assign(size_t(3) * sheet.width * sheet.height, 255);
  const std::array<unsigned char, 3> ink = {40, 40, 40};
  for (int i = 0; i < n; ++i) {
    const Image& tile = tiles[size_t(i)];
    const int cellX = pad + (i % cols) * cellW, cellY = pad + (i / cols) * cellH;
    const int ox = cellX + (tileW - tile.width) / 2, oy = cellY + (tileH - tile.height) / 2;
    for (int y = 0; y < tile.height; ++y)
      std::copy_n(&tile.rgb[size_t(y) * tile.width * 3], size_t(tile.width) * 3,
                  &sheet.rgb[(size_t(oy + y) * sheet.width + ox) * 3]);
    if (!captions.empty()) {
      const std::string text = detail::fitText(captions[size_t(i)], tileW, textScale);
      const int tx = cellX + (tileW - detail::textWidth(text, textScale)) / 2;
      detail::drawText(sheet, tx, cellY + tileH + pad / 2, text, textScale, ink);
    }
  }
  if (clusters > 0) {
    const int top = rows * cellH + pad;
    for (int x = pad; x < sheet.width - pad; ++x) {  // a thin rule above the legend
      unsigned char* p = &sheet.rgb[(size_t(top) * sheet.width + x) * 3];
      p[0] = p[1] = p[2] = 200;
    }
    detail::drawText(sheet, pad, top + pad + (swatch - lineH) / 2, "clusters:", textScale, ink);
    for (int c = 0; c < clusters; ++c) {
      const int x = itemPos[size_t(c)].first, y = top + itemPos[size_t(c)].second;
      const auto col = labelColor(c);
      for (int yy = y; yy < y + swatch; ++yy)
        for (int xx = x; xx < x + swatch; ++xx) {
          unsigned char* p = &sheet.rgb[(size_t(yy) * sheet.width + xx) * 3];
          p[0] = col[0];
          p[1] = col[1];
          p[2] = col[2];
        }
      detail::drawText(sheet, x + swatch + 4, y + (swatch - lineH) / 2, std::to_string(c), textScale, ink);
    }
  }
  return sheet;
}

}  // namespace coseg
