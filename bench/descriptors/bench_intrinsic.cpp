// SPDX-License-Identifier: GPL-3.0-or-later
// Cost of the intrinsic descriptors (heat geodesics, AGD, conformal factor,
// shape contexts, heat kernel signature) and of the whole descriptor set, on
// icospheres and capsules of about 5k, 20k and 80k triangles. The icospheres
// are the hard case for the HKS's Lanczos (eigenvalues of multiplicity
// 2 l + 1, checked and completed by the inertia count).
#include <benchmark/benchmark.h>

#include <map>

#include "../../tests/descriptors/shapes.hpp"
#include "coseg/agd.hpp"
#include "coseg/conformal_factor.hpp"
#include "coseg/descriptors.hpp"
#include "coseg/geodesic.hpp"
#include "coseg/hks.hpp"
#include "coseg/shape_context.hpp"

using namespace coseg;

namespace {

// range(0): icosphere level (4, 5, 6 -> 5120, 20480, 81920 faces);
// range(1): 0 icosphere, 1 capsule of the same face count.
struct Input {
  Mesh mesh;
  DualGraph dual;
};

const Input& input(const benchmark::State& state) {
  static std::map<std::pair<int, int>, Input> cache;
  const auto key = std::make_pair(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  auto it = cache.find(key);
  if (it == cache.end()) {
    Input in;
    const int level = key.first;
    if (key.second == 0) {
      in.mesh = shapes::icosphere(level);
    } else {
      // 2 * segments * (2 caps + length rings) ~ 20 * 4^level.
      const int faces = 20 << (2 * level);
      const int segments = level == 4 ? 40 : level == 5 ? 80 : 160;
      const int rings = faces / (2 * segments);
      in.mesh = shapes::capsule(0.5, 3.0, segments, rings / 6, rings - 2 * (rings / 6));
    }
    in.dual = buildDualGraph(in.mesh);
    it = cache.emplace(key, std::move(in)).first;
  }
  return it->second;
}

void setCounters(benchmark::State& state, const Input& in) {
  state.counters["faces"] = in.mesh.triangleCount();
}

void Args(benchmark::internal::Benchmark* b) {
  for (int shape : {0, 1})
    for (int level : {4, 5, 6}) b->Args({level, shape});
  b->Unit(benchmark::kMillisecond)->UseRealTime();
}

void BM_HeatGeodesicsBuild(benchmark::State& state) {
  const Input& in = input(state);
  for (auto _ : state) benchmark::DoNotOptimize(HeatGeodesics(in.mesh));
  setCounters(state, in);
}
BENCHMARK(BM_HeatGeodesicsBuild)->Apply(Args);

void BM_HeatGeodesicsOneSource(benchmark::State& state) {
  const Input& in = input(state);
  const HeatGeodesics geodesics(in.mesh);
  for (auto _ : state) benchmark::DoNotOptimize(geodesics.distancesFromFaces({0}));
  setCounters(state, in);
}
BENCHMARK(BM_HeatGeodesicsOneSource)->Apply(Args);

void BM_FarthestPointSamples32(benchmark::State& state) {
  const Input& in = input(state);
  const HeatGeodesics geodesics(in.mesh);
  for (auto _ : state) benchmark::DoNotOptimize(farthestPointSamples(geodesics, in.dual));
  setCounters(state, in);
}
BENCHMARK(BM_FarthestPointSamples32)->Apply(Args);

void BM_Agd(benchmark::State& state) {  // build + 32 samples + average
  const Input& in = input(state);
  for (auto _ : state) benchmark::DoNotOptimize(averageGeodesicDistance(in.mesh, in.dual));
  setCounters(state, in);
}
BENCHMARK(BM_Agd)->Apply(Args);

void BM_ConformalFactor(benchmark::State& state) {
  const Input& in = input(state);
  for (auto _ : state) benchmark::DoNotOptimize(conformalFactor(in.mesh, in.dual));
  setCounters(state, in);
}
BENCHMARK(BM_ConformalFactor)->Apply(Args);

void BM_ShapeContextFromSamples(benchmark::State& state) {  // the part not shared with the AGD
  const Input& in = input(state);
  const HeatGeodesics geodesics(in.mesh);
  const GeodesicSamples samples = farthestPointSamples(geodesics, in.dual);
  for (auto _ : state) benchmark::DoNotOptimize(shapeContexts(in.mesh, in.dual, samples));
  setCounters(state, in);
}
BENCHMARK(BM_ShapeContextFromSamples)->Apply(Args);

void BM_LaplacianSpectrum47(benchmark::State& state) {  // the HKS's eigenpairs
  const Input& in = input(state);
  for (auto _ : state) benchmark::DoNotOptimize(laplacianSpectrum(in.mesh, 47));
  setCounters(state, in);
}
BENCHMARK(BM_LaplacianSpectrum47)->Apply(Args);

void BM_HeatKernelSignature(benchmark::State& state) {  // 48 eigenpairs, then 5 times
  const Input& in = input(state);
  for (auto _ : state) benchmark::DoNotOptimize(heatKernelSignature(in.mesh, in.dual));
  setCounters(state, in);
}
BENCHMARK(BM_HeatKernelSignature)->Apply(Args);

void BM_IntrinsicSet(benchmark::State& state) {  // AGD + CF + SC as computeDescriptors runs them, minus the SDF
  const Input& in = input(state);
  for (auto _ : state) {
    const HeatGeodesics geodesics(in.mesh);
    const GeodesicSamples samples = farthestPointSamples(geodesics, in.dual);
    benchmark::DoNotOptimize(averageGeodesicDistance(in.mesh, in.dual, samples));
    benchmark::DoNotOptimize(shapeContexts(in.mesh, in.dual, samples));
    benchmark::DoNotOptimize(conformalFactor(in.mesh, in.dual));
  }
  setCounters(state, in);
}
BENCHMARK(BM_IntrinsicSet)->Apply(Args);

void BM_ComputeDescriptors(benchmark::State& state) {  // everything, SDF included, concurrently
  const Input& in = input(state);
  for (auto _ : state) benchmark::DoNotOptimize(computeDescriptors(in.mesh, in.dual));
  setCounters(state, in);
}
BENCHMARK(BM_ComputeDescriptors)->Apply(Args);

}  // namespace

BENCHMARK_MAIN();
