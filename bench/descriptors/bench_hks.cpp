// SPDX-License-Identifier: GPL-3.0-or-later
// Cost of the heat kernel signature (48 eigenpairs by shift-invert Lanczos,
// then 5 times) on icospheres and capsules of about 5k, 20k and 80k
// triangles; the icospheres are the hard case for Lanczos (eigenvalues of
// multiplicity 2 l + 1, checked and completed by the inertia count).
#include <benchmark/benchmark.h>

#include <map>

#include "../../tests/descriptors/shapes.hpp"
#include "coseg/hks.hpp"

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

void Args(benchmark::internal::Benchmark* b) {
  for (int shape : {0, 1})
    for (int level : {4, 5, 6}) b->Args({level, shape});
  b->Unit(benchmark::kMillisecond)->UseRealTime();
}

void BM_LaplacianSpectrum47(benchmark::State& state) {
  const Input& in = input(state);
  for (auto _ : state) benchmark::DoNotOptimize(laplacianSpectrum(in.mesh, 47));
  state.counters["faces"] = in.mesh.triangleCount();
}
BENCHMARK(BM_LaplacianSpectrum47)->Apply(Args);

void BM_HeatKernelSignature(benchmark::State& state) {
  const Input& in = input(state);
  for (auto _ : state) benchmark::DoNotOptimize(heatKernelSignature(in.mesh, in.dual));
  state.counters["faces"] = in.mesh.triangleCount();
}
BENCHMARK(BM_HeatKernelSignature)->Apply(Args);

}  // namespace

BENCHMARK_MAIN();
