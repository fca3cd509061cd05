// SPDX-License-Identifier: GPL-3.0-or-later
// Timing of the over-segmentation (synthetic animals of ~5k, 20k, 80k faces).
#include <benchmark/benchmark.h>

#include <map>

#include "coseg/dual_graph.hpp"
#include "coseg/patches.hpp"
#include "coseg/synthetic.hpp"

namespace {

struct Prepared {
  coseg::Mesh mesh;
  coseg::DualGraph graph;
};

const Prepared& animal(int faces) {
  static std::map<int, Prepared> cache;
  auto it = cache.find(faces);
  if (it != cache.end()) return it->second;
  coseg::SyntheticOptions o;
  o.kind = coseg::SyntheticKind::Animal;
  o.shapes = 1;
  o.minFaces = faces;
  o.maxFaces = faces + 2;
  auto family = coseg::syntheticFamily(o);
  Prepared p{family[0].mesh, coseg::buildDualGraph(family[0].mesh)};
  return cache.emplace(faces, std::move(p)).first->second;
}

void BM_OverSegment(benchmark::State& state) {
  const Prepared& p = animal(static_cast<int>(state.range(0)));
  coseg::OverSegmentationOptions o;
  int patches = 0;
  for (auto _ : state) {
    auto s = coseg::overSegment(p.mesh, p.graph, o);
    patches = s.patchCount;
    benchmark::DoNotOptimize(s.patchOfTriangle.data());
  }
  state.counters["faces"] = p.mesh.triangleCount();
  state.counters["patches"] = patches;
}
BENCHMARK(BM_OverSegment)->Arg(5000)->Arg(20000)->Arg(80000)->Unit(benchmark::kMillisecond);


}  // namespace

BENCHMARK_MAIN();
