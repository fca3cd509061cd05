// SPDX-License-Identifier: GPL-3.0-or-later
// Timing of the initial co-segmentation of 20 shapes x 30 patches.
#include <benchmark/benchmark.h>

#include <random>
#include <vector>

#include "coseg/initial.hpp"

namespace {

void BM_InitialCoSegmentation(benchmark::State& state) {
  const int shapes = 20, patches = 30, facesPerPatch = 200;
  std::mt19937_64 rng(1);
  std::normal_distribution<double> g(0.0, 0.1);
  std::vector<Eigen::VectorXd> area(shapes);
  std::vector<coseg::FaceDescriptors> desc(shapes);
  std::vector<coseg::OverSegmentation> seg(shapes);
  using K = coseg::DescriptorKind;
  for (int s = 0; s < shapes; ++s) {
    const int nt = patches * facesPerPatch;
    area[s] = Eigen::VectorXd::Ones(nt);
    desc[s].values.resize(nt, 8);
    desc[s].names = {"agd", "cf", "sdf", "sc0", "sc1", "sc2", "sc3", "sc4"};
    desc[s].kinds = {K::Agd, K::ConformalFactor, K::Sdf, K::ShapeContext, K::ShapeContext,
                     K::ShapeContext, K::ShapeContext, K::ShapeContext};
    seg[s].patchOfTriangle.resize(nt);
    seg[s].patchCount = patches;
    for (int t = 0; t < nt; ++t) {
      const int p = t / facesPerPatch;
      seg[s].patchOfTriangle[t] = p;
      for (int c = 0; c < 8; ++c) desc[s].values(t, c) = 0.1 * ((p * (c + 1)) % 5) + g(rng);
    }
  }
  std::vector<coseg::InitialShape> view;
  for (int s = 0; s < shapes; ++s) view.push_back({&area[s], &desc[s], &seg[s]});
  coseg::CommonOptions common;
  common.clusters = 5;
  for (auto _ : state) {
    auto r = coseg::initialCoSegmentation(view, common);
    benchmark::DoNotOptimize(r.labels.data());
  }
}
BENCHMARK(BM_InitialCoSegmentation)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
