// SPDX-License-Identifier: GPL-3.0-or-later
#include "coseg/synthetic.hpp"

#include <tbb/parallel_for.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <functional>
#include <random>

#include "coseg/errors.hpp"
#include "coseg/random.hpp"
#include "synthetic/implicit_mesher.hpp"

namespace coseg {
namespace {

using Eigen::Vector2d;
using Eigen::Vector3d;
using synthetic_detail::IndexedMesh;

constexpr double kPi = 3.14159265358979323846;

using random::Random;

// ---------------------------------------------------------------------------
// Implicit primitives: (near-)signed distances, negative inside.

struct Primitive {
  enum class Type { RoundBox, TaperedCapsule, Ellipsoid };
  Type type;
  Vector3d a;  // RoundBox: centre; capsule: first end; ellipsoid: centre
  Vector3d b;  // RoundBox: half extents; capsule: second end; ellipsoid: radii
  double r0;   // RoundBox: corner rounding; capsule: radius at a
  double r1;   // capsule: radius at b
  int part;    // label of the faces nearest to this primitive
  double blend;  // smooth-union width with everything before it in the list

  double distance(const Vector3d& p) const {
    switch (type) {
      case Type::RoundBox: {
        const Vector3d q = (p - a).cwiseAbs() - b + Vector3d::Constant(r0);
        return q.cwiseMax(0.0).norm() + std::min(q.maxCoeff(), 0.0) - r0;
      }
      case Type::TaperedCapsule: {
        const Vector3d ab = b - a;
        const double t = std::clamp((p - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
        return (p - a - t * ab).norm() - (r0 + t * (r1 - r0));
      }
      case Type::Ellipsoid: {
        // Quilez's bound: exact on the surface, a good distance nearby.
        const Vector3d q = p - a;
        const double k0 = q.cwiseQuotient(b).norm();
        const double k1 = q.cwiseQuotient(b.cwiseProduct(b)).norm();
        if (k1 < 1e-300) return -b.minCoeff();
        return k0 * (k0 - 1.0) / k1;
      }
    }
    return 0;
  }

  Eigen::AlignedBox3d bounds() const {
    switch (type) {
      case Type::RoundBox: return {a - b, a + b};
      case Type::TaperedCapsule: {
        const double r = std::max(r0, r1);
        Eigen::AlignedBox3d box(a.cwiseMin(b), a.cwiseMax(b));
        return {box.min() - Vector3d::Constant(r), box.max() + Vector3d::Constant(r)};
      }
      case Type::Ellipsoid: return {a - b, a + b};
    }
    return {};
  }
};

// Polynomial smooth minimum: a rounded concave crease of width ~k where two
// parts meet (k = 0 gives the plain union, a sharp crease).
double smoothMin(double x, double y, double k) {
  if (k <= 0) return std::min(x, y);
  const double h = std::max(k - std::abs(x - y), 0.0) / k;
  return std::min(x, y) - 0.25 * h * h * k;
}

struct ImplicitShape {
  std::vector<Primitive> primitives;
  /// Radius of the thinnest part: sets the marching grid spacing.
  double thinnest = 0;

  double operator()(const Vector3d& p) const {
    double d = primitives[0].distance(p);
    for (size_t i = 1; i < primitives.size(); ++i) d = smoothMin(d, primitives[i].distance(p), primitives[i].blend);
    return d;
  }

  int nearestPart(const Vector3d& p) const {
    int best = 0;
    double bestDistance = primitives[0].distance(p);
    for (size_t i = 1; i < primitives.size(); ++i) {
      const double d = primitives[i].distance(p);
      if (d < bestDistance) {
        bestDistance = d;
        best = static_cast<int>(i);
      }
    }
    return primitives[best].part;
  }

  Eigen::AlignedBox3d bounds() const {
    Eigen::AlignedBox3d box = primitives[0].bounds();
    for (const Primitive& p : primitives) box.extend(p.bounds());
    return box;
  }
};

Primitive roundBox(const Vector3d& centre, const Vector3d& halfExtents, double rounding, int part, double blend) {
  return {Primitive::Type::RoundBox, centre, halfExtents, rounding, 0.0, part, blend};
}
Primitive capsule(const Vector3d& from, const Vector3d& to, double radiusFrom, double radiusTo, int part, double blend) {
  return {Primitive::Type::TaperedCapsule, from, to, radiusFrom, radiusTo, part, blend};
}
Primitive ellipsoid(const Vector3d& centre, const Vector3d& radii, int part, double blend) {
  return {Primitive::Type::Ellipsoid, centre, radii, 0.0, 0.0, part, blend};
}

// Table, y up, feet on y = 0, about 1.2-1.8 wide. Parts: 0 top, 1 leg.
ImplicitShape makeTable(Random& rng) {
  const double width = rng.uniform(1.2, 1.8);
  const double depth = width * rng.uniform(0.5, 0.8);
  const double thickness = rng.uniform(0.07, 0.12);
  const double height = rng.uniform(0.55, 1.0);  // underside of the top
  const double legHalfWidth = rng.uniform(0.05, 0.08);
  const double inset = rng.uniform(0.02, 0.12);
  const bool roundLegs = rng.coin();
  const double taper = roundLegs ? rng.uniform(0.65, 1.0) : 1.0;
  const double topY = height + 0.5 * thickness;

  ImplicitShape shape;
  shape.primitives.push_back(roundBox({0, topY, 0}, {0.5 * width, 0.5 * thickness, 0.5 * depth},
                                      std::min(0.02, thickness / 3), 0, 0));
  const double blend = 0.3 * legHalfWidth;  // a narrow fillet under the top: a concave crease
  for (int sx : {-1, 1})
    for (int sz : {-1, 1}) {
      const double x = sx * (0.5 * width - inset - legHalfWidth);
      const double z = sz * (0.5 * depth - inset - legHalfWidth);
      if (roundLegs) {
        const double footRadius = taper * legHalfWidth;
        // The rounded upper end stays inside the top, so the top shows no bump.
        const double upperEnd = std::min(topY, topY + 0.5 * thickness - legHalfWidth - 0.01);
        shape.primitives.push_back(capsule({x, upperEnd, z}, {x, footRadius, z}, legHalfWidth, footRadius, 1, blend));
      } else {
        shape.primitives.push_back(
            roundBox({x, 0.5 * topY, z}, {legHalfWidth, 0.5 * topY, legHalfWidth}, 0.25 * legHalfWidth, 1, blend));
      }
    }
  shape.thinnest = std::min(taper * legHalfWidth, 0.5 * thickness);
  return shape;
}

// Quadruped, y up, x forward, feet on y = 0. Parts: 0 torso, 1 leg, 2 head (with neck), 3 tail.
ImplicitShape makeAnimal(Random& rng) {
  const double halfLength = rng.uniform(0.75, 1.15);
  const double halfHeight = rng.uniform(0.28, 0.42);
  const double halfWidth = rng.uniform(0.25, 0.36);
  const double legLength = rng.uniform(0.45, 1.0);
  const double legRadius = std::min(rng.uniform(0.08, 0.13), 0.3 * halfWidth);
  const double footRadius = legRadius * rng.uniform(0.6, 0.85);
  const double frontX = halfLength * rng.uniform(0.45, 0.6);
  const double backX = -halfLength * rng.uniform(0.45, 0.6);
  const double headRadius = rng.uniform(0.18, 0.3);
  const double snout = rng.uniform(1.1, 1.5);
  const double neckRadius = headRadius * rng.uniform(0.45, 0.6);
  const double headForward = headRadius * rng.uniform(0.3, 0.9);
  const double headUp = headRadius * rng.uniform(0.4, 1.4);
  const double tailRadius = rng.uniform(0.06, 0.09);
  const double tailLength = rng.uniform(0.4, 0.9);
  const double tailAngle = rng.uniform(-0.5, 0.9);  // radians above the horizontal
  const double centreY = legLength + footRadius;

  ImplicitShape shape;
  shape.primitives.push_back(ellipsoid({0, centreY, 0}, {halfLength, halfHeight, halfWidth}, 0, 0));
  for (double x : {frontX, backX})
    for (int sz : {-1, 1}) {
      // Legs at +-0.45 halfWidth with radius <= 0.3 halfWidth: they leave the
      // torso from below, and a pair stays >= 0.3 halfWidth apart.
      const double z = sz * 0.45 * halfWidth;
      shape.primitives.push_back(capsule({x, centreY, z}, {x, footRadius, z}, legRadius,
                                         footRadius, 1, 0.3 * legRadius));
    }
  const Vector3d headCentre(halfLength + headForward, centreY + halfHeight + headUp, 0);
  shape.primitives.push_back(capsule({0.8 * halfLength, centreY + 0.3 * halfHeight, 0}, headCentre,
                                     1.2 * neckRadius, neckRadius, 2, 0.4 * neckRadius));
  shape.primitives.push_back(ellipsoid(headCentre + Vector3d(0.3 * headRadius, 0, 0),
                                       {snout * headRadius, headRadius, 0.85 * headRadius}, 2, 0.3 * headRadius));
  const Vector3d tailStart(-0.85 * halfLength, centreY + 0.3 * halfHeight, 0);
  const Vector3d tailEnd = tailStart + tailLength * Vector3d(-std::cos(tailAngle), std::sin(tailAngle), 0);
  shape.primitives.push_back(capsule(tailStart, tailEnd, tailRadius, 0.75 * tailRadius, 3, 0.5 * tailRadius));
  // The gap between a pair of legs must be resolved too, or the grid bridges it.
  const double legGap = 0.9 * halfWidth - 2 * legRadius;
  shape.thinnest = std::min({0.75 * tailRadius, footRadius, neckRadius, 0.5 * legGap});
  return shape;
}

struct MemberGeometry {
  IndexedMesh mesh;
  std::vector<int> labels;
};

// Marching tetrahedra fine enough for the thinnest part and for 1.6x the
// target, then quadric-error collapses down to the target.
MemberGeometry meshImplicit(const ImplicitShape& shape, const Eigen::Matrix3d& gridRotation, int targetFaces,
                            int maxFaces, const std::string& name) {
  using namespace synthetic_detail;
  // The grid is turned against the shape: flat faces parallel to grid planes
  // would make rows of slivers (vertices bunched near grid points).
  const ScalarField field = [&shape, &gridRotation](const Vector3d& p) { return shape(gridRotation.transpose() * p); };
  // A ball of radius >= 0.87 h always holds a grid point, so spacing
  // thinnest / 1.25 keeps every part (down to the tail's tip) in one piece.
  const double featureSpacing = shape.thinnest / 1.25;
  const Eigen::AlignedBox3d shapeBox = shape.bounds();
  Eigen::AlignedBox3d box;
  for (int corner = 0; corner < 8; ++corner)
    box.extend(gridRotation * shapeBox.corner(static_cast<Eigen::AlignedBox3d::CornerType>(corner)));
  auto march = [&](double spacing) {
    const Vector3d margin = Vector3d::Constant(2 * spacing + 0.05);
    IndexedMesh m = marchingTetrahedra(field, box.min() - margin, box.max() + margin, spacing);
    keepLargestComponent(m);
    return m;
  };
  // A coarse pass estimates how the count scales (as 1 / spacing^2).
  const double coarse = 2 * featureSpacing;
  const IndexedMesh estimate = march(coarse);
  const double wanted = 1.6 * targetFaces;
  double spacing = std::min(featureSpacing, coarse * std::sqrt(double(estimate.triangles.size()) / wanted));
  IndexedMesh mesh = march(spacing);
  for (int attempt = 0; attempt < 3 && double(mesh.triangles.size()) < 1.2 * targetFaces; ++attempt) {
    spacing *= std::sqrt(double(mesh.triangles.size()) / wanted);
    mesh = march(spacing);
  }
  // Every kind is a topological sphere (V - E + F = 2, E = 3F/2 when
  // closed); a grid too coarse for a thin slab or a narrow gap can punch a
  // hole or bridge a gap, so refine until the topology is right. Collapses
  // keep the topology from then on.
  for (int attempt = 0;
       static_cast<long>(mesh.vertices.size()) - static_cast<long>(mesh.triangles.size()) / 2 != 2; ++attempt) {
    if (attempt == 4)
      throw SolverError("synthetic shape '" + name + "': marching does not give a sphere-like surface");
    spacing *= 0.75;
    mesh = march(spacing);
  }
  const int count = collapseToTarget(mesh, targetFaces, field, 0.1 * spacing);
  if (count > maxFaces)
    throw SolverError("synthetic shape '" + name + "': simplification stopped at " + std::to_string(count) +
                      " triangles, above maxFaces " + std::to_string(maxFaces));
  MemberGeometry out;
  out.mesh = std::move(mesh);
  for (Vector3d& v : out.mesh.vertices) v = gridRotation.transpose() * v;  // back to the shape's frame
  out.labels.reserve(out.mesh.triangles.size());
  for (const auto& t : out.mesh.triangles) {
    const auto& V = out.mesh.vertices;
    out.labels.push_back(shape.nearestPart((V[t[0]] + V[t[1]] + V[t[2]]) / 3));
  }
  return out;
}

// ---------------------------------------------------------------------------
// Goblet: a profile (r, y) from the bottom pole to the pole at the bottom of
// the cup's hollow, revolved about the y axis.

struct ProfileSegment {
  std::vector<Vector2d> points;  // densely sampled, in profile order
  int part = 0;
};

void appendCurve(std::vector<Vector2d>& pts, int samples, const std::function<Vector2d(double)>& curve) {
  for (int i = pts.empty() ? 0 : 1; i <= samples; ++i) pts.push_back(curve(double(i) / samples));
}

// Parts: 0 base, 1 stem, 2 cup.
std::vector<ProfileSegment> gobletProfile(Random& rng) {
  const double baseRadius = rng.uniform(0.3, 0.6);
  const double baseThickness = rng.uniform(0.04, 0.1);
  const double baseRise = rng.uniform(0.02, 0.15);
  const double stemRadius = rng.uniform(0.035, 0.08);
  const double stemTop = stemRadius * rng.uniform(0.8, 1.3);
  const double stemHeight = rng.uniform(0.25, 0.8);
  const double knot = rng.uniform(0.0, 0.8);
  const double knotAt = rng.uniform(0.3, 0.7);
  const double cupRadius = rng.uniform(0.3, 0.65);
  const double cupHeight = rng.uniform(0.35, 0.8);
  const double bowlShape = rng.uniform(0.6, 1.0);  // <= 1 keeps the hollow inside the wall (see below)
  const double rimHalf = rng.uniform(0.012, 0.03);
  const double bottom = cupHeight * rng.uniform(0.12, 0.3);

  const int n = 64;
  std::vector<ProfileSegment> segs(3);
  // Base: flat sole, rounded edge, a top rising to the stem (the concave crease).
  segs[0].part = 0;
  auto& base = segs[0].points;
  const double e = 0.45 * baseThickness;
  appendCurve(base, n, [&](double s) { return Vector2d((baseRadius - e) * s, 0); });
  appendCurve(base, n / 2, [&](double s) {
    const double a = -0.5 * kPi + 0.5 * kPi * s;
    return Vector2d(baseRadius - e + e * std::cos(a), e + e * std::sin(a));
  });
  appendCurve(base, n / 4, [&](double s) { return Vector2d(baseRadius, e + (baseThickness - 2 * e) * s); });
  appendCurve(base, n / 2, [&](double s) {
    const double a = 0.5 * kPi * s;
    return Vector2d(baseRadius - e + e * std::cos(a), baseThickness - e + e * std::sin(a));
  });
  appendCurve(base, n, [&](double s) {
    return Vector2d(baseRadius - e + (stemRadius - (baseRadius - e)) * s, baseThickness + baseRise * s * s);
  });
  // Stem, possibly with a knot.
  const double stemBottomY = baseThickness + baseRise;
  segs[1].part = 1;
  segs[1].points.push_back(base.back());
  appendCurve(segs[1].points, n, [&](double s) {
    const double bulge = knot * stemRadius * std::exp(-std::pow((s - knotAt) / 0.1, 2));
    return Vector2d(stemRadius + (stemTop - stemRadius) * s + bulge, stemBottomY + stemHeight * s);
  });
  // Cup: outer bowl leaving the stem horizontally (the second concave crease),
  // a rounded rim, and the hollow down to its pole. With bowlShape <= 1 the
  // outer radius at any height exceeds the hollow's by at least
  // min(stemTop, 2 rimHalf), so the wall never self-intersects.
  const double cupY = stemBottomY + stemHeight;
  const double topY = cupY + cupHeight;
  const double hollow = cupRadius - 2 * rimHalf;
  const double hollowDepth = cupHeight - bottom;
  segs[2].part = 2;
  auto& cup = segs[2].points;
  cup.push_back(segs[1].points.back());
  appendCurve(cup, 2 * n, [&](double s) {
    const double a = 0.5 * kPi * s;
    return Vector2d(stemTop + (cupRadius - stemTop) * std::pow(std::sin(a), bowlShape), cupY + cupHeight * (1 - std::cos(a)));
  });
  appendCurve(cup, n / 2, [&](double s) {
    const double a = kPi * s;
    return Vector2d(cupRadius - rimHalf + rimHalf * std::cos(a), topY + rimHalf * std::sin(a));
  });
  appendCurve(cup, 2 * n, [&](double s) {
    const double a = 0.5 * kPi * (1 - s);
    return Vector2d(hollow * std::sin(a), topY - hollowDepth * std::cos(a));
  });
  return segs;
}

double polylineLength(const std::vector<Vector2d>& pts) {
  double length = 0;
  for (size_t i = 1; i < pts.size(); ++i) length += (pts[i] - pts[i - 1]).norm();
  return length;
}

// `intervals` points spaced evenly by arc length, after the first point
// (the segment's end is the last one).
void resample(const std::vector<Vector2d>& pts, int intervals, std::vector<Vector2d>& out) {
  std::vector<double> cumulative(pts.size(), 0.0);
  for (size_t i = 1; i < pts.size(); ++i) cumulative[i] = cumulative[i - 1] + (pts[i] - pts[i - 1]).norm();
  size_t j = 1;
  for (int k = 1; k <= intervals; ++k) {
    if (k == intervals) {
      out.push_back(pts.back());
      break;
    }
    const double target = cumulative.back() * k / intervals;
    while (j + 1 < pts.size() && cumulative[j] < target) ++j;
    const double span = cumulative[j] - cumulative[j - 1];
    const double s = span > 0 ? (target - cumulative[j - 1]) / span : 0.0;
    out.push_back(pts[j - 1] + s * (pts[j] - pts[j - 1]));
  }
}

MemberGeometry meshGoblet(Random& rng, int targetFaces, int minFaces, int maxFaces, const std::string& name) {
  const std::vector<ProfileSegment> segs = gobletProfile(rng);
  std::vector<double> lengths;
  double total = 0, radiusIntegral = 0;
  for (const auto& s : segs) {
    lengths.push_back(polylineLength(s.points));
    total += lengths.back();
    for (size_t i = 1; i < s.points.size(); ++i)
      radiusIntegral += 0.5 * (s.points[i].x() + s.points[i - 1].x()) * (s.points[i] - s.points[i - 1]).norm();
  }
  const double meanRadius = radiusIntegral / total;
  // Square cells: profile step total / K = ring step 2 pi meanRadius / m, and
  // 2 m (K - 1) triangles; look near that for the count closest to the target.
  auto intervalsOf = [&](int k) {
    std::vector<int> per;
    for (double l : lengths) per.push_back(std::max(3, static_cast<int>(std::lround(k * l / total))));
    return per;
  };
  const int m0 = std::max(8, static_cast<int>(std::lround(std::sqrt(targetFaces * kPi * meanRadius / total))));
  int bestM = -1, bestK = -1;
  long bestError = -1;
  for (int m = std::max(8, m0 - 12); m <= m0 + 12; ++m) {
    const int k0 = targetFaces / (2 * m) + 1;
    for (int k = std::max(9, k0 - 6); k <= k0 + 6; ++k) {
      const std::vector<int> per = intervalsOf(k);
      int sum = 0;
      for (int p : per) sum += p;
      const long faces = 2L * m * (sum - 1);
      if (faces < minFaces || faces > maxFaces) continue;
      const long error = std::labs(faces - targetFaces);
      if (bestError < 0 || error < bestError) {
        bestError = error;
        bestM = m;
        bestK = k;
      }
    }
  }
  if (bestM < 0)
    throw InvalidInput("synthetic shape '" + name + "': no goblet tessellation has between minFaces " +
                       std::to_string(minFaces) + " and maxFaces " + std::to_string(maxFaces) + " triangles");
  const int m = bestM;
  const std::vector<int> per = intervalsOf(bestK);

  // Profile points p_0 (bottom pole) .. p_K (hollow's pole); interval i is labeled by its segment.
  std::vector<Vector2d> profile{segs[0].points.front()};
  std::vector<int> intervalPart;
  for (size_t s = 0; s < segs.size(); ++s) {
    resample(segs[s].points, per[s], profile);
    intervalPart.insert(intervalPart.end(), per[s], segs[s].part);
  }
  const int K = static_cast<int>(profile.size()) - 1;
  const int rings = K - 1;

  MemberGeometry out;
  auto& V = out.mesh.vertices;
  auto& F = out.mesh.triangles;
  V.emplace_back(0, profile[0].y(), 0);
  for (int k = 1; k <= rings; ++k) {
    // Alternate rings are turned by half a step, so the bands are made of
    // near-isosceles triangles rather than right ones.
    const double offset = (k % 2) * kPi / m;
    for (int j = 0; j < m; ++j) {
      const double a = offset + 2 * kPi * j / m;
      V.emplace_back(profile[k].x() * std::cos(a), profile[k].y(), profile[k].x() * std::sin(a));
    }
  }
  V.emplace_back(0, profile[K].y(), 0);
  const int south = 0, north = static_cast<int>(V.size()) - 1;
  auto ring = [&](int k, int j) { return 1 + (k - 1) * m + (j % m); };
  for (int j = 0; j < m; ++j) {
    F.push_back({south, ring(1, j + 1), ring(1, j)});
    out.labels.push_back(intervalPart[0]);
  }
  for (int k = 1; k < rings; ++k)
    for (int j = 0; j < m; ++j) {
      // Quad A = (k, j), B = (k, j+1), C = (k+1, j+1), D = (k+1, j): split
      // along the diagonal that joins a vertex to the one turned towards it.
      const int A = ring(k, j), B = ring(k, j + 1), C = ring(k + 1, j + 1), D = ring(k + 1, j);
      if (k % 2 == 0) {  // ring k+1 is turned forward: D sits between A and B
        F.push_back({A, B, D});
        F.push_back({B, C, D});
      } else {  // ring k is turned forward: A sits between D and C
        F.push_back({A, B, C});
        F.push_back({A, C, D});
      }
      out.labels.push_back(intervalPart[k]);
      out.labels.push_back(intervalPart[k]);
    }
  for (int j = 0; j < m; ++j) {
    F.push_back({ring(rings, j), ring(rings, j + 1), north});
    out.labels.push_back(intervalPart[K - 1]);
  }
  return out;
}

// ---------------------------------------------------------------------------

double signedVolume(const IndexedMesh& mesh) {
  double volume = 0;
  for (const auto& t : mesh.triangles)
    volume += mesh.vertices[t[0]].dot(mesh.vertices[t[1]].cross(mesh.vertices[t[2]]));
  return volume / 6;
}

// Shoemake's uniformly distributed rotation from three uniform numbers in [0, 1).
Eigen::Matrix3d uniformRotation(double u1, double u2, double u3) {
  const Eigen::Quaterniond q(std::sqrt(u1) * std::cos(2 * kPi * u3), std::sqrt(1 - u1) * std::sin(2 * kPi * u2),
                             std::sqrt(1 - u1) * std::cos(2 * kPi * u2), std::sqrt(u1) * std::sin(2 * kPi * u3));
  return q.normalized().toRotationMatrix();
}

void validate(const SyntheticOptions& o) {
  if (o.shapes < 1) throw InvalidInput("synthetic options: shapes is " + std::to_string(o.shapes) + ", must be >= 1");
  if (o.minFaces < 500)
    throw InvalidInput("synthetic options: minFaces is " + std::to_string(o.minFaces) +
                       ", must be >= 500 to keep thin parts");
  if (o.maxFaces > 2'000'000)
    throw InvalidInput("synthetic options: maxFaces is " + std::to_string(o.maxFaces) + ", must be <= 2000000");
  if (o.maxFaces < o.minFaces || (o.maxFaces == o.minFaces && o.minFaces % 2 != 0))
    throw InvalidInput("synthetic options: face range [" + std::to_string(o.minFaces) + ", " +
                       std::to_string(o.maxFaces) + "] holds no even count");
  if (!(o.minScale > 0) || !(o.maxScale >= o.minScale) || !std::isfinite(o.maxScale))
    throw InvalidInput("synthetic options: scale range [" + std::to_string(o.minScale) + ", " +
                       std::to_string(o.maxScale) + "] must satisfy 0 < minScale <= maxScale");
}

LabeledMesh makeMember(const SyntheticOptions& options, int index) {
  const std::string name = syntheticKindName(options.kind) + "_" + (index < 10 ? "0" : "") + std::to_string(index);
  Random rng(random::mixSeed(options.seed ^ random::mixSeed(static_cast<uint64_t>(index) + 1)));
  // Draw order is fixed: face target, scale, rotation, marching grid rotation, then the shape.
  int target = static_cast<int>(std::lround(rng.logUniform(options.minFaces, options.maxFaces)));
  target = std::clamp(target, options.minFaces, options.maxFaces);
  if (target % 2 != 0) target += target < options.maxFaces ? 1 : -1;  // closed meshes have even counts
  const double scale = rng.logUniform(options.minScale, options.maxScale);
  const double u1 = rng.uniform(), u2 = rng.uniform(), u3 = rng.uniform();
  // Drawn into variables first: the order in which a call's arguments are
  // evaluated is unspecified (g++ goes right to left, clang left to right),
  // and the same seed must give the same family whatever the compiler. This
  // order is the one g++ builds have always used.
  const double g3 = rng.uniform(), g2 = rng.uniform(), g1 = rng.uniform();
  const Eigen::Matrix3d gridRotation = uniformRotation(g1, g2, g3);

  MemberGeometry geometry;
  switch (options.kind) {
    case SyntheticKind::Goblet: geometry = meshGoblet(rng, target, options.minFaces, options.maxFaces, name); break;
    case SyntheticKind::Table:
      geometry = meshImplicit(makeTable(rng), gridRotation, target, options.maxFaces, name);
      break;
    case SyntheticKind::Animal:
      geometry = meshImplicit(makeAnimal(rng), gridRotation, target, options.maxFaces, name);
      break;
  }
  // Both constructions orient consistently; this makes "consistently" outward.
  if (signedVolume(geometry.mesh) < 0)
    for (auto& t : geometry.mesh.triangles) std::swap(t[1], t[2]);

  // Centre, scale, and turn by a uniformly random rotation.
  const Eigen::Matrix3d rotation = options.randomRotation ? uniformRotation(u1, u2, u3) : Eigen::Matrix3d::Identity();
  const auto& P = geometry.mesh.vertices;
  Eigen::AlignedBox3d box;
  for (const auto& p : P) box.extend(p);
  const Vector3d centre = box.center();
  Eigen::MatrixXd V(P.size(), 3);
  for (size_t i = 0; i < P.size(); ++i) V.row(i) = (scale * (rotation * (P[i] - centre))).transpose();
  Eigen::MatrixXi F(geometry.mesh.triangles.size(), 3);
  for (size_t i = 0; i < geometry.mesh.triangles.size(); ++i)
    for (int k = 0; k < 3; ++k) F(i, k) = geometry.mesh.triangles[i][k];

  LabeledMesh member;
  member.name = name;
  member.mesh = makeMesh(V, F, name);
  member.labels = Eigen::Map<const Eigen::VectorXi>(geometry.labels.data(), geometry.labels.size());
  member.partNames = syntheticPartNames(options.kind);
  std::vector<char> seen(member.partNames.size(), 0);
  for (int l : geometry.labels) seen[l] = 1;
  for (size_t p = 0; p < seen.size(); ++p)
    if (!seen[p]) throw SolverError("synthetic shape '" + name + "': part '" + member.partNames[p] + "' got no faces");
  return member;
}

void appendNumber(std::string& s, double x) {
  char buffer[32];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, x);  // shortest round-trip form
  s.append(buffer, result.ptr);
}

}  // namespace

SyntheticKind parseSyntheticKind(const std::string& name) {
  std::string lower = name;
  for (char& c : lower) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (lower == "goblet") return SyntheticKind::Goblet;
  if (lower == "table") return SyntheticKind::Table;
  if (lower == "animal") return SyntheticKind::Animal;
  throw InvalidInput("unknown synthetic kind '" + name + "': expected goblet, table or animal");
}

std::string syntheticKindName(SyntheticKind kind) {
  switch (kind) {
    case SyntheticKind::Goblet: return "goblet";
    case SyntheticKind::Table: return "table";
    case SyntheticKind::Animal: return "animal";
  }
  return "unknown";
}

std::vector<std::string> syntheticPartNames(SyntheticKind kind) {
  switch (kind) {
    case SyntheticKind::Goblet: return {"base", "stem", "cup"};
    case SyntheticKind::Table: return {"top", "leg"};
    case SyntheticKind::Animal: return {"torso", "leg", "head", "tail"};
  }
  return {};
}

std::vector<LabeledMesh> syntheticFamily(const SyntheticOptions& options) {
  validate(options);
  std::vector<LabeledMesh> family(options.shapes);
  // Each member from its own seed into its own slot: any thread count gives the same family.
  tbb::parallel_for(0, options.shapes, [&](int i) { family[i] = makeMember(options, i); });
  return family;
}

void writeFamily(const std::vector<LabeledMesh>& family, const std::string& dir) {
  for (const LabeledMesh& member : family) {
    const int triangles = member.mesh.triangleCount();
    if (member.labels.size() != triangles)
      throw InvalidInput("synthetic shape '" + member.name + "': " + std::to_string(member.labels.size()) +
                         " labels for " + std::to_string(triangles) + " triangles");
    for (int t = 0; t < triangles; ++t)
      if (member.labels[t] < 0 || member.labels[t] >= static_cast<int>(member.partNames.size()))
        throw InvalidInput("synthetic shape '" + member.name + "': triangle " + std::to_string(t) + " has label " +
                           std::to_string(member.labels[t]) + ", outside the " +
                           std::to_string(member.partNames.size()) + " part names");
    for (const std::string& part : member.partNames)
      if (part.empty() || std::any_of(part.begin(), part.end(), [](unsigned char c) { return std::isspace(c); }))
        throw InvalidInput("synthetic shape '" + member.name + "': part name '" + part +
                           "' must be one word for the labels file");
  }
  std::error_code error;
  std::filesystem::create_directories(dir, error);
  if (error) throw IoError("cannot create folder '" + dir + "': " + error.message());

  for (const LabeledMesh& member : family) {
    const Mesh& mesh = member.mesh;
    std::string off = "OFF\n" + std::to_string(mesh.vertexCount()) + " " + std::to_string(mesh.triangleCount()) + " 0\n";
    for (int v = 0; v < mesh.vertexCount(); ++v) {
      for (int k = 0; k < 3; ++k) {
        appendNumber(off, mesh.V(v, k));
        off += k < 2 ? ' ' : '\n';
      }
    }
    for (int t = 0; t < mesh.triangleCount(); ++t)
      off += "3 " + std::to_string(mesh.F(t, 0)) + " " + std::to_string(mesh.F(t, 1)) + " " +
             std::to_string(mesh.F(t, 2)) + "\n";
    const std::string base = (std::filesystem::path(dir) / member.name).string();
    writeFileAtomically(base + ".off", off);

    std::string labels;
    for (size_t part = 0; part < member.partNames.size(); ++part) {
      std::string faces;
      for (int t = 0; t < mesh.triangleCount(); ++t)
        if (member.labels[t] == static_cast<int>(part)) {
          if (!faces.empty()) faces += ' ';
          faces += std::to_string(t + 1);
        }
      if (faces.empty()) continue;
      labels += member.partNames[part] + "\n" + faces + "\n";
    }
    writeFileAtomically(base + "_labels.txt", labels);
  }
}

}  // namespace coseg
