// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
/// \file ray_caster.hpp
/// Closest-hit ray casting against the triangles of one mesh.
///
/// The acceleration structure (an Embree 3 BVH, robust mode, high build
/// quality) is built once in the constructor and serves any number of
/// `cast` calls, from any number of threads. Embree is hidden behind the
/// pimpl, so including this header pulls in nothing but Eigen.
///
/// Results depend only on each ray (no shared state), so a batch gives the
/// same answer bit for bit at any thread count.
#include <Eigen/Core>
#include <memory>

#include "coseg/mesh.hpp"

namespace coseg {

/// Per-ray result of `RayCaster::cast`.
struct RayHits {
  /// #R: distance from the origin to the closest hit along the (normalized)
  /// direction, in mesh units; +infinity where the ray hits nothing in
  /// (tnear, +inf).
  Eigen::VectorXd distance;
  /// #R: the hit triangle (row of Mesh::F), or -1 on a miss.
  Eigen::VectorXi triangle;
};

class RayCaster {
 public:
  /// Builds the scene of `mesh`'s triangles (degenerate ones included: they
  /// are never hit). The mesh is copied (as floats); it need not outlive the
  /// caster.
  /// \throw InvalidInput if the mesh has no triangles.
  /// \throw SolverError if Embree fails (the message is Embree's).
  explicit RayCaster(const Mesh& mesh);
  ~RayCaster();
  RayCaster(RayCaster&&) noexcept;
  RayCaster& operator=(RayCaster&&) noexcept;
  RayCaster(const RayCaster&) = delete;
  RayCaster& operator=(const RayCaster&) = delete;

  /// Casts #R rays and returns the closest hit of each.
  /// \param origins    #R x 3 ray origins.
  /// \param directions #R x 3 ray directions (any nonzero length; normalized
  ///                   internally, so distances are Euclidean).
  /// \param tnear      #R per-ray start distances (>= 0), or a single entry
  ///                   used for every ray: hits closer than this are ignored
  ///                   (the usual guard against re-hitting the surface a ray
  ///                   leaves from).
  /// \throw InvalidInput on mismatched sizes, non-finite values, a zero
  ///        direction, a negative tnear or an origin too far out for Embree
  ///        (beyond 2^56, or about 2^24 times the largest coordinate of a
  ///        mesh that reaches past 2^32).
  /// \throw SolverError if Embree reports an error.
  /// Multithreaded (oneTBB) over chunks of rays.
  RayHits cast(const Eigen::MatrixXd& origins, const Eigen::MatrixXd& directions,
               const Eigen::VectorXd& tnear) const;

  /// Number of triangles in the scene (the mesh's #T).
  int triangleCount() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace coseg
