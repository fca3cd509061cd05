// SPDX-License-Identifier: GPL-3.0-or-later
// Embree 3 behind the RayCaster pimpl: one device and one scene per caster.
#include "coseg/ray_caster.hpp"

#include <embree3/rtcore.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <xmmintrin.h>

#include <cmath>
#include <limits>
#include <mutex>
#include <string>

#include "coseg/errors.hpp"

namespace coseg {

namespace {

const char* embreeErrorName(RTCError code) {
  switch (code) {
    case RTC_ERROR_NONE: return "no error";
    case RTC_ERROR_UNKNOWN: return "unknown error";
    case RTC_ERROR_INVALID_ARGUMENT: return "invalid argument";
    case RTC_ERROR_INVALID_OPERATION: return "invalid operation";
    case RTC_ERROR_OUT_OF_MEMORY: return "out of memory";
    case RTC_ERROR_UNSUPPORTED_CPU: return "unsupported CPU";
    case RTC_ERROR_CANCELLED: return "cancelled";
  }
  return "unrecognized error";
}

// Rays per Embree packet.
constexpr int kPacket = 8;
// Packets per task (512 rays): large enough to amortize the task, small
// enough to balance two cores on batches of a few thousand rays.
constexpr std::ptrdiff_t kPacketsPerChunk = 64;
// Coordinates of the scene are kept within +-2^32 (RayCaster::Impl::scale);
// ray origins up to 2^56 from it are taken (Embree's limit is 1.8e18 ~ 2^60.7).
constexpr double kLargestCoordinate = 4294967296.0;
constexpr double kLargestOrigin = 72057594037927936.0;

}  // namespace

struct RayCaster::Impl {
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
  int triangles = 0;
  // The scene is the mesh times this power of two: 1 but for a mesh whose
  // coordinates reach past 2^32, which is brought within it, so that every
  // ray Embree sees is valid (Embree asserts |origin| < 1.8e18). Powers of
  // two scale doubles exactly; distances are divided back.
  double scale = 1;
  // The first error Embree reported through the callback (which may run on
  // any thread), with its text.
  std::mutex errorMutex;
  std::string errorText;

  static void onError(void* user, RTCError code, const char* message) {
    auto* self = static_cast<Impl*>(user);
    std::lock_guard<std::mutex> lock(self->errorMutex);
    if (self->errorText.empty())
      self->errorText = std::string(embreeErrorName(code)) + (message ? std::string(": ") + message : "");
  }

  // Throws SolverError if Embree reported anything since the last check.
  void check(const char* what) {
    std::string text;
    {
      std::lock_guard<std::mutex> lock(errorMutex);
      text.swap(errorText);
    }
    if (text.empty() && device) {
      const RTCError code = rtcGetDeviceError(device);
      if (code != RTC_ERROR_NONE) text = embreeErrorName(code);
    }
    if (!text.empty()) throw SolverError(std::string("Embree failed while ") + what + ": " + text);
  }

  ~Impl() {
    if (scene) rtcReleaseScene(scene);
    if (device) rtcReleaseDevice(device);
  }
};

RayCaster::RayCaster(const Mesh& mesh) : impl_(std::make_unique<Impl>()) {
  const int nt = mesh.triangleCount();
  const int nv = mesh.vertexCount();
  if (nt == 0) throw InvalidInput("ray caster: mesh '" + mesh.source + "' has no triangles");
  impl_->triangles = nt;

  // An empty config string: Embree picks the best ISA of this CPU and, built
  // with TBB tasking, runs its BVH build inside the caller's TBB arena.
  impl_->device = rtcNewDevice(nullptr);
  if (!impl_->device)
    throw SolverError(std::string("Embree could not create a device: ") + embreeErrorName(rtcGetDeviceError(nullptr)));
  rtcSetDeviceErrorFunction(impl_->device, &Impl::onError, impl_.get());

  impl_->scene = rtcNewScene(impl_->device);
  impl_->check("creating the scene");
  // Robust traversal: rays through shared edges and vertices must not slip
  // between two triangles (a closed mesh must stay closed for the SDF).
  rtcSetSceneFlags(impl_->scene, RTC_SCENE_FLAG_ROBUST);
  rtcSetSceneBuildQuality(impl_->scene, RTC_BUILD_QUALITY_HIGH);

  RTCGeometry geometry = rtcNewGeometry(impl_->device, RTC_GEOMETRY_TYPE_TRIANGLE);
  impl_->check("creating the triangle geometry");
  rtcSetGeometryBuildQuality(geometry, RTC_BUILD_QUALITY_HIGH);
  // Embree allocates (and pads) the buffers itself, as its SIMD loads require.
  auto* vertices = static_cast<float*>(rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                               3 * sizeof(float), static_cast<size_t>(nv)));
  auto* indices = static_cast<unsigned*>(rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                                 3 * sizeof(unsigned), static_cast<size_t>(nt)));
  if (!vertices || !indices) {
    rtcReleaseGeometry(geometry);
    impl_->check("allocating the mesh buffers");
    throw SolverError("Embree failed while allocating the mesh buffers");
  }
  const double largest = nv > 0 ? mesh.V.cwiseAbs().maxCoeff() : 0;
  if (largest > kLargestCoordinate) impl_->scale = std::ldexp(1.0, 31 - std::ilogb(largest));
  for (int v = 0; v < nv; ++v)
    for (int k = 0; k < 3; ++k) vertices[3 * v + k] = static_cast<float>(mesh.V(v, k) * impl_->scale);
  for (int t = 0; t < nt; ++t)
    for (int k = 0; k < 3; ++k) indices[3 * t + k] = static_cast<unsigned>(mesh.F(t, k));
  rtcCommitGeometry(geometry);
  rtcAttachGeometry(impl_->scene, geometry);
  rtcReleaseGeometry(geometry);
  rtcCommitScene(impl_->scene);
  impl_->check("building the scene");
}

RayCaster::~RayCaster() = default;
RayCaster::RayCaster(RayCaster&&) noexcept = default;
RayCaster& RayCaster::operator=(RayCaster&&) noexcept = default;

int RayCaster::triangleCount() const { return impl_->triangles; }

RayHits RayCaster::cast(const Eigen::MatrixXd& origins, const Eigen::MatrixXd& directions,
                        const Eigen::VectorXd& tnear) const {
  const Eigen::Index n = origins.rows();
  if (origins.cols() != 3 || directions.cols() != 3)
    throw InvalidInput("ray caster: origins and directions must have 3 columns (got " +
                       std::to_string(origins.cols()) + " and " + std::to_string(directions.cols()) + ")");
  if (directions.rows() != n)
    throw InvalidInput("ray caster: " + std::to_string(n) + " origins but " + std::to_string(directions.rows()) +
                       " directions");
  if (tnear.size() != n && tnear.size() != 1)
    throw InvalidInput("ray caster: tnear has " + std::to_string(tnear.size()) + " entries, expected 1 or " +
                       std::to_string(n));
  for (Eigen::Index r = 0; r < n; ++r) {
    const double tn = tnear.size() == 1 ? tnear(0) : tnear(r);
    if (!origins.row(r).allFinite() || !directions.row(r).allFinite())
      throw InvalidInput("ray caster: ray " + std::to_string(r) + " has a non-finite origin or direction");
    if (directions.row(r).squaredNorm() == 0)
      throw InvalidInput("ray caster: ray " + std::to_string(r) + " has a zero direction");
    if (origins.row(r).cwiseAbs().maxCoeff() * impl_->scale > kLargestOrigin)
      throw InvalidInput("ray caster: ray " + std::to_string(r) + " starts too far from the mesh");
    if (!(tn >= 0) || !std::isfinite(tn))
      throw InvalidInput("ray caster: ray " + std::to_string(r) + " has tnear " + std::to_string(tn) +
                         ", expected a finite value >= 0");
  }

  RayHits hits;
  hits.distance.resize(n);
  hits.triangle.resize(n);
  RTCScene scene = impl_->scene;
  const float inf = std::numeric_limits<float>::infinity();
  const double scale = impl_->scale;

  // Packets are the fixed sets of rays [8p, 8p + 8), whatever the thread
  // count and the way TBB splits the range: the traversal order of a packet
  // (which decides between two triangles hit at exactly the same distance,
  // on a shared edge) then never depends on the scheduling.
  const Eigen::Index packets = (n + kPacket - 1) / kPacket;
  tbb::parallel_for(tbb::blocked_range<Eigen::Index>(0, packets, kPacketsPerChunk), [&](const tbb::blocked_range<Eigen::Index>& range) {
    // Embree asks for flush-to-zero and denormals-are-zero (measured: 15%
    // faster); set them for this chunk only and restore the caller's mode.
    const unsigned savedCsr = _mm_getcsr();
    _mm_setcsr(savedCsr | 0x8040u);
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    // Packets of 8 rays (one AVX register per coordinate); a trailing partial
    // packet is masked.
    alignas(32) RTCRayHit8 packet;
    alignas(32) int valid[kPacket];
    for (Eigen::Index p = range.begin(); p < range.end(); ++p) {
      const Eigen::Index begin = p * kPacket;
      const int count = static_cast<int>(std::min<Eigen::Index>(kPacket, n - begin));
      for (int lane = 0; lane < kPacket; ++lane) {
        const Eigen::Index r = begin + (lane < count ? lane : 0);
        valid[lane] = lane < count ? -1 : 0;
        const Eigen::Vector3d d = directions.row(r).normalized();
        packet.ray.org_x[lane] = static_cast<float>(origins(r, 0) * scale);
        packet.ray.org_y[lane] = static_cast<float>(origins(r, 1) * scale);
        packet.ray.org_z[lane] = static_cast<float>(origins(r, 2) * scale);
        packet.ray.dir_x[lane] = static_cast<float>(d.x());
        packet.ray.dir_y[lane] = static_cast<float>(d.y());
        packet.ray.dir_z[lane] = static_cast<float>(d.z());
        packet.ray.tnear[lane] = static_cast<float>((tnear.size() == 1 ? tnear(0) : tnear(r)) * scale);
        packet.ray.tfar[lane] = inf;
        packet.ray.time[lane] = 0.0f;
        packet.ray.mask[lane] = ~0u;
        packet.ray.id[lane] = static_cast<unsigned>(lane);
        packet.ray.flags[lane] = 0;
        packet.hit.geomID[lane] = RTC_INVALID_GEOMETRY_ID;
        packet.hit.primID[lane] = RTC_INVALID_GEOMETRY_ID;
        packet.hit.instID[0][lane] = RTC_INVALID_GEOMETRY_ID;
      }
      rtcIntersect8(valid, scene, &context, &packet);
      for (int lane = 0; lane < count; ++lane) {
        const Eigen::Index r = begin + lane;
        if (packet.hit.geomID[lane] == RTC_INVALID_GEOMETRY_ID) {
          hits.distance(r) = std::numeric_limits<double>::infinity();
          hits.triangle(r) = -1;
        } else {
          hits.distance(r) = static_cast<double>(packet.ray.tfar[lane]) / scale;
          hits.triangle(r) = static_cast<int>(packet.hit.primID[lane]);
        }
      }
    }
    _mm_setcsr(savedCsr);
  });
  impl_->check("casting rays");
  return hits;
}

}  // namespace coseg
