// SPDX-License-Identifier: GPL-3.0-or-later
// The refine stage at the sizes of a PSB category (20 shapes, ~400k faces):
// GMM fit and evaluation on 400k x 6 points, alpha-expansion on a 20k-node
// mesh-like dual graph for k = 4..8, the maxflow graph's allocation (why one
// graph is reset and reused across moves), and the whole iteration.
#include <benchmark/benchmark.h>

#include <cmath>
#include <random>

#include <maxflow/graph.h>

#include "coseg/gmm.hpp"
#include "coseg/graph_cut.hpp"
#include "coseg/refine.hpp"

namespace {

/// n x 6 points from 3 well separated Gaussians, with area-like weights.
struct Points {
  Eigen::MatrixXd X;
  Eigen::VectorXd w;
};

Points plantedPoints(int n) {
  std::mt19937_64 rng(1);
  std::normal_distribution<double> normal;
  std::uniform_real_distribution<double> uniform(0.2, 1.8);
  Points p;
  p.X.resize(n, 6);
  p.w.resize(n);
  for (int i = 0; i < n; ++i) {
    const int k = i % 3;
    for (int c = 0; c < 6; ++c) p.X(i, c) = normal(rng) * (1.0 + 0.3 * c) + (c == k ? 5.0 : 0.0);
    p.w[i] = uniform(rng);
  }
  return p;
}

/// A side x side grid, two triangles per cell: 2 side^2 nodes, degree 3, as
/// the dual graph of a closed-ish triangle mesh. Planted labels in k vertical
/// bands; data costs -ln(p + 1e-6) of a noisy posterior; Eq. 7-like weights.
coseg::LabelingProblem meshLikeProblem(int side, int k, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal;
  std::uniform_real_distribution<double> bend(0.0, 0.3);
  const int n = 2 * side * side;
  coseg::LabelingProblem p;
  p.nodes = n;
  p.labels = k;
  p.dataCost.resize(n, k);
  for (int t = 0; t < n; ++t) {
    const int i = (t / 2) / side;
    const int planted = i * k / side;
    Eigen::VectorXd logit(k);
    for (int l = 0; l < k; ++l) logit[l] = 1.5 * normal(rng) + (l == planted ? 2.0 : 0.0);
    const Eigen::VectorXd prob = (logit.array() - logit.maxCoeff()).exp().matrix();
    for (int l = 0; l < k; ++l) p.dataCost(t, l) = -std::log(prob[l] / prob.sum() + 1e-6);
  }
  auto add = [&](int a, int b, double length) {
    const double theta = std::max(bend(rng), 1e-3);
    p.edges.push_back({a, b, 0.5 * -std::log(theta / M_PI) * length});
  };
  for (int i = 0; i < side; ++i)
    for (int j = 0; j < side; ++j) {
      const int lower = 2 * (i * side + j);
      add(lower, lower + 1, 1.2);
      if (j > 0) add(lower, 2 * (i * side + j - 1) + 1, 0.9);
      if (i + 1 < side) add(lower, 2 * ((i + 1) * side + j) + 1, 0.9);
    }
  return p;
}

void BM_GmmFit400k(benchmark::State& state) {
  const Points p = plantedPoints(400000);
  coseg::GmmOptions options;
  options.maxSamples = static_cast<int>(state.range(0));
  options.tolerance = std::pow(10.0, -static_cast<double>(state.range(1)));
  for (auto _ : state) benchmark::DoNotOptimize(coseg::GaussianMixture::fit(p.X, p.w, options));
  state.SetLabel((options.maxSamples == 0 ? "all points" : "subsample " + std::to_string(options.maxSamples)) +
                 ", tolerance 1e-" + std::to_string(state.range(1)));
}
BENCHMARK(BM_GmmFit400k)
    ->Args({20000, 4})
    ->Args({20000, 6})
    ->Args({0, 4})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1)
    ->UseRealTime();

// Fitting 3 components to one Gaussian (a cluster whose faces are alike) is
// EM's slow case: the likelihood is flat, so it runs until maxIterations or
// the tolerance stops it.
void BM_GmmFitUnimodal(benchmark::State& state) {
  std::mt19937_64 rng(2);
  std::normal_distribution<double> normal;
  Eigen::MatrixXd X(20000, 6);
  for (Eigen::Index i = 0; i < X.size(); ++i) X.data()[i] = normal(rng);
  coseg::GmmOptions options;
  options.tolerance = std::pow(10.0, -static_cast<double>(state.range(0)));
  for (auto _ : state) benchmark::DoNotOptimize(coseg::GaussianMixture::fit(X, Eigen::VectorXd::Ones(20000), options));
  state.SetLabel("20000 x 6, tolerance 1e-" + std::to_string(state.range(0)));
}
BENCHMARK(BM_GmmFitUnimodal)->Arg(3)->Arg(4)->Arg(6)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_GmmLogDensity400k(benchmark::State& state) {
  const Points p = plantedPoints(400000);
  const coseg::GaussianMixture gmm = coseg::GaussianMixture::fit(p.X, p.w, {});
  for (auto _ : state) benchmark::DoNotOptimize(gmm.logDensity(p.X));
  state.SetItemsProcessed(state.iterations() * p.X.rows());
}
BENCHMARK(BM_GmmLogDensity400k)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_AlphaExpansion20k(benchmark::State& state) {
  const int k = static_cast<int>(state.range(0));
  const coseg::LabelingProblem p = meshLikeProblem(100, k, 3);
  // Start from the per-node cheapest label, as refine does on the first
  // iteration's noisy faces.
  Eigen::VectorXi start(p.nodes);
  for (int t = 0; t < p.nodes; ++t) p.dataCost.row(t).minCoeff(&start[t]);
  coseg::AlphaExpansionResult r;
  for (auto _ : state) {
    r = coseg::alphaExpansion(p, start, {});
    benchmark::DoNotOptimize(r.energy);
  }
  state.counters["sweeps"] = r.sweeps;
  state.counters["moves"] = static_cast<double>(r.energyPerMove.size());
}
BENCHMARK(BM_AlphaExpansion20k)->DenseRange(4, 8)->Unit(benchmark::kMillisecond)->UseRealTime();

// One expansion move's graph built in a freshly allocated maxflow::Graph
// versus in one that is reset() and refilled: the difference is what reuse
// saves per move.
void BM_MaxflowGraphBuild(benchmark::State& state) {
  using Graph = maxflow::Graph<double, double, double>;
  const bool reuse = state.range(0) != 0;
  const coseg::LabelingProblem p = meshLikeProblem(100, 4, 3);
  Graph shared(p.nodes, static_cast<int>(p.edges.size()));
  for (auto _ : state) {
    Graph* g = &shared;
    Graph* fresh = nullptr;
    if (reuse) {
      shared.reset();
    } else {
      fresh = new Graph(p.nodes, static_cast<int>(p.edges.size()));
      g = fresh;
    }
    g->add_node(p.nodes);
    for (const auto& e : p.edges) g->add_edge(e.a, e.b, e.weight, e.weight);
    for (int t = 0; t < p.nodes; ++t) g->add_tweights(t, p.dataCost(t, 0), p.dataCost(t, 1));
    benchmark::DoNotOptimize(g->get_node_num());
    delete fresh;
  }
  state.SetLabel(reuse ? "reset and refill" : "new graph");
}
BENCHMARK(BM_MaxflowGraphBuild)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

// The whole iteration: `shapes` grid shapes of 20k faces, 6-D features,
// 4 planted bands, 30% of the initial labels wrong, up to 5 iterations.
void BM_Refine(benchmark::State& state) {
  const int shapes = static_cast<int>(state.range(0));
  const int side = 100, k = 4;
  std::vector<coseg::DualGraph> graphs(shapes);
  std::vector<Eigen::MatrixXd> features(shapes);
  std::vector<Eigen::VectorXi> initial(shapes);
  std::mt19937_64 rng(9);
  std::normal_distribution<double> normal;
  std::uniform_real_distribution<double> uniform;
  for (int s = 0; s < shapes; ++s) {
    const coseg::LabelingProblem p = meshLikeProblem(side, k, 10 + s);
    coseg::DualGraph& g = graphs[s];
    g.area = Eigen::VectorXd::Constant(p.nodes, 0.5);
    for (const auto& e : p.edges) {
      coseg::DualEdge d;
      d.a = e.a, d.b = e.b, d.length = 1.0, d.bend = std::exp(-e.weight / 0.5) * M_PI;
      g.edges.push_back(d);
    }
    features[s].resize(p.nodes, 6);
    initial[s].resize(p.nodes);
    for (int t = 0; t < p.nodes; ++t) {
      const int planted = ((t / 2) / side) * k / side;
      for (int c = 0; c < 6; ++c) features[s](t, c) = normal(rng) + (c == planted ? 2.5 : 0.0);
      initial[s][t] = uniform(rng) < 0.3 ? static_cast<int>(rng() % k) : planted;
    }
  }
  std::vector<coseg::RefineShape> input;
  for (int s = 0; s < shapes; ++s) input.push_back({&graphs[s], &features[s]});
  const coseg::CommonOptions common{k};
  coseg::RefineOptions options;
  coseg::RefineResult r;
  for (auto _ : state) benchmark::DoNotOptimize(r = coseg::refine(input, initial, common, options));
  state.counters["iterations"] = static_cast<double>(r.iterations.size());
  state.SetItemsProcessed(state.iterations() * shapes * 2 * side * side);
}
BENCHMARK(BM_Refine)->Arg(4)->Arg(20)->Unit(benchmark::kMillisecond)->Iterations(1)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
