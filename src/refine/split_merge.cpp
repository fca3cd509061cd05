// SPDX-License-Identifier: GPL-3.0-or-later
// The split-and-merge moves (RefineOptions::splitMergeCandidates): ranking
// them from a pass's models, applying them, the presence guard, and the
// rounds that try them and keep the best.
#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

#include <tbb/parallel_for.h>

#include "coseg/spread.hpp"

#include "coseg/random.hpp"
#include "refine/refine_parts.hpp"

namespace coseg::refine_parts {
namespace {

/// Merge cluster `from` into `into` (none if into < 0: `from` is a cluster
/// that lost its faces), then give the faces of `split` for which
/// `component` is 1 the label `from`.
struct SplitMergeMove {
  int into = -1, from = -1, split = -1;
  std::vector<Eigen::VectorXi> component;  // per shape, per face: 0 or 1 (faces of `split` only)
  /// Merges a role split into two groups of shapes (roleSplits).
  bool joinsRole = false;
};

/// Per active cluster j of a pass: its two-Gaussian split, fitted within
/// shapes, and what it gains over one Gaussian.
struct SplitFits {
  /// Log-likelihood gain of two Gaussians over one; -inf where there is no split.
  std::vector<double> gain;
  std::vector<std::optional<GaussianMixture>> two;
  /// Per shape (row), the area-weighted mean feature of the cluster's faces
  /// there (zero where the shape has none), subtracted before the fit.
  std::vector<Eigen::MatrixXd> offset;
};

/// k x k: the area-weighted overlaps P_a . P_b of the pass's posteriors,
/// summed over shapes in order (Ueda et al. 2000).
Eigen::MatrixXd posteriorGram(const RefineState& state, const Pass& pass) {
  const int k = static_cast<int>(pass.last.active.size());
  std::vector<Eigen::MatrixXd> gram(state.shapeCount, Eigen::MatrixXd::Zero(k, k));
  runOwned(
      *state.spread, state.owners,
      [&](size_t s) {
        Eigen::MatrixXd P(state.features[s].rows(), k);
        for (int j = 0; j < k; ++j)
          P.col(j) = modelLogDensity(state, pass.last.models[j], s, pass.last.active[j], pass.context).array() +
                     pass.last.logPrior[j];
        for (Eigen::Index t = 0; t < P.rows(); ++t) {
          const double mx = P.row(t).maxCoeff();
          P.row(t) = (P.row(t).array() - mx).exp();
          P.row(t) /= P.row(t).sum();
        }
        gram[s] = P.transpose() * state.area[s].asDiagonal() * P;
      },
      [&](size_t s, std::string& out) { bytes::putMatrix(out, gram[s]); },
      [&](size_t s, bytes::Reader& in) { gram[s] = in.getMatrix<Eigen::MatrixXd>(); });
  Eigen::MatrixXd G = Eigen::MatrixXd::Zero(k, k);
  for (const auto& g : gram) G += g;
  return G;
}

/// Shape s's input to the context split of cluster c (the label context q
/// given): per face of c the area-weighted mean context (the weighted
/// proximities to every other cluster) of its connected piece of c, so that
/// the split divides c's pieces by what they border, not its faces (rows of
/// other clusters are 0). `pieces`, when given, receives the number of c's
/// pieces holding >= 2% of the shape's area.
Eigen::MatrixXd pieceContext(const RefineState& state, const Labels& labels, size_t s, int c, const Context& q,
                             int* pieces = nullptr) {
  const DualGraph& g = *state.graphs[s];
  const Eigen::VectorXi& l = labels[s];
  const Eigen::Index n = l.size();
  Eigen::MatrixXd X = Eigen::MatrixXd::Zero(n, state.context.columns);
  std::vector<char> seen(static_cast<size_t>(n), 0);
  std::vector<int> piece;
  const double total = std::max(state.area[s].sum(), 1e-300);
  if (pieces) *pieces = 0;
  for (Eigen::Index t0 = 0; t0 < n; ++t0) {
    if (l[t0] != c || seen[t0]) continue;
    piece.assign(1, static_cast<int>(t0));
    seen[t0] = 1;
    for (size_t i = 0; i < piece.size(); ++i)
      for (int e = g.offset[piece[i]]; e < g.offset[piece[i] + 1]; ++e)
        if (const int u = g.neighbor[e]; l[u] == c && !seen[u]) seen[u] = 1, piece.push_back(u);
    Eigen::RowVectorXd mean = Eigen::RowVectorXd::Zero(state.context.columns);
    double w = 0;
    for (int t : piece) {
      Eigen::Index col = 0;
      for (int c2 = 0; c2 < state.clusters; ++c2)
        if (c2 != c) mean[col++] += state.area[s][t] * q[s](t, c2);
      w += state.area[s][t];
    }
    if (w > 0) mean *= state.options.contextWeight / w;
    for (int t : piece) X.row(t) = mean;
    if (pieces && w >= 0.02 * total) ++*pieces;
  }
  return X;
}

/// Each active cluster's split, fitted on its faces' features (with a
/// context q, their pieceContext) after each shape's own mean of the
/// cluster is removed: the split follows what varies inside the shapes, not
/// what tells them apart. With a context q, only a cluster in two or more
/// pieces in at least half of the shapes is split.
SplitFits fitSplits(const RefineState& state, const Pass& pass, int round, const Context& q) {
  const int k = static_cast<int>(pass.last.active.size());
  const size_t n = state.shapeCount;
  SplitFits fits{std::vector<double>(k, -std::numeric_limits<double>::infinity()),
                 std::vector<std::optional<GaussianMixture>>(k), std::vector<Eigen::MatrixXd>(k)};
  // With a context: per shape, per cluster, its pieces (on the shape's owner).
  std::vector<Eigen::VectorXi> pieces(n, Eigen::VectorXi::Zero(k));
  if (!q.empty())
    runOwned(
        *state.spread, state.owners,
        [&](size_t s) {
          for (int j = 0; j < k; ++j) pieceContext(state, pass.labels, s, pass.last.active[j], q, &pieces[s][j]);
        },
        [&](size_t s, std::string& out) { bytes::putMatrix(out, pieces[s]); },
        [&](size_t s, bytes::Reader& in) { pieces[s] = in.getMatrix<Eigen::VectorXi>(); });
  std::vector<int> split, clusterOf;
  std::vector<GmmOptions> options;
  for (int j = 0; j < k; ++j) {
    const int c = pass.last.active[j];
    Eigen::Index count = 0;
    size_t inPieces = 0;
    for (size_t s = 0; s < n; ++s) {
      inPieces += pieces[s][j] >= 2;
      for (Eigen::Index t = 0; t < pass.labels[s].size(); ++t)
        if (pass.labels[s][t] == c && state.area[s][t] > 0) ++count;
    }
    if (count < 4 || (!q.empty() && 2 * inPieces < n)) continue;
    GmmOptions g = state.options.gmm;
    g.tightnessColumns = state.options.tightnessPrior;
    g.seed = random::deriveSeed(random::deriveSeed(state.seed, random::salt::kSplitFit + static_cast<std::uint64_t>(round)),
                                static_cast<std::uint64_t>(c));
    split.push_back(j), clusterOf.push_back(c), options.push_back(g);
  }
  // Each shape's rows of a cluster lose their weighted mean there (the
  // offset, kept on the shape's owner, which alone reads it).
  const Eigen::Index columns = q.empty() ? state.d : state.context.columns;
  for (int j : split) fits.offset[j] = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(n), columns);
  const std::vector<ClusterRows> samples = gatherSamples(
      state, pass.labels, clusterOf, options, columns, false,
      [&](int i, size_t s, const std::vector<Eigen::Index>& faces, Eigen::Ref<Eigen::MatrixXd> rows) {
        const int j = split[i], c = clusterOf[i];
        const Eigen::MatrixXd context = q.empty() ? Eigen::MatrixXd() : pieceContext(state, pass.labels, s, c, q);
        const Eigen::MatrixXd& source = q.empty() ? state.features[s] : context;
        double w = 0;
        for (Eigen::Index t = 0; t < pass.labels[s].size(); ++t)
          if (pass.labels[s][t] == c && state.area[s][t] > 0)
            fits.offset[j].row(s) += state.area[s][t] * source.row(t), w += state.area[s][t];
        if (w > 0) fits.offset[j].row(s) /= w;
        for (size_t f = 0; f < faces.size(); ++f)
          rows.row(static_cast<Eigen::Index>(f)) = source.row(faces[f]) - fits.offset[j].row(s);
      });
  // Each cluster's split is fitted by one process (spread.hpp).
  runOwned(
      *state.spread, itemOwners(static_cast<int>(split.size()), state.spread->ranks()),
      [&](size_t i) {
        const int j = split[i];
        GmmOptions g = options[i];
        g.components = 1;
        const GaussianMixture one = GaussianMixture::fitSamples(samples[i].X, samples[i].w, g);
        g.components = 2;
        fits.two[j] = GaussianMixture::fitSamples(samples[i].X, samples[i].w, g);
        if (fits.two[j]->components() == 2) fits.gain[j] = fits.two[j]->logLikelihood() - one.logLikelihood();
      },
      [&](size_t i, std::string& out) {
        bytes::put<double>(out, fits.gain[split[i]]);
        fits.two[split[i]]->appendBytes(out);
      },
      [&](size_t i, bytes::Reader& in) {
        fits.gain[split[i]] = in.get<double>();
        fits.two[split[i]] = GaussianMixture::readBytes(in);
      });
  return fits;
}

/// Per cluster, its share of the set's area.
std::vector<double> areaShares(const RefineState& state, const Labels& labels) {
  std::vector<double> share(state.clusters, 0.0);
  for (size_t s = 0; s < state.shapeCount; ++s)
    for (Eigen::Index t = 0; t < labels[s].size(); ++t)
      if (labels[s][t] >= 0) share[labels[s][t]] += std::max(0.0, state.area[s][t]);
  for (double& a : share) a = state.totalArea > 0 ? a / state.totalArea : 0.0;
  return share;
}

/// The clusters that hold at least RefineOptions::refillShare of the area
/// (with a share of 0: any area).
int presentClusters(const RefineState& state, const Labels& labels) {
  int n = 0;
  for (double a : areaShares(state, labels)) n += a > 0 && a >= state.options.refillShare;
  return n;
}

/// Per shape, per cluster: whether the cluster holds at least 2% of the
/// shape's area (one scan). The presence guard and the role splits use it.
std::vector<std::vector<bool>> presence(const RefineState& state, const Labels& labels) {
  std::vector<std::vector<bool>> out(state.shapeCount, std::vector<bool>(state.clusters, false));
  std::vector<double> a(state.clusters);
  for (size_t s = 0; s < state.shapeCount; ++s) {
    std::fill(a.begin(), a.end(), 0.0);
    double total = 0;
    for (Eigen::Index t = 0; t < labels[s].size(); ++t) {
      const double at = std::max(0.0, state.area[s][t]);
      total += at;
      if (labels[s][t] >= 0) a[labels[s][t]] += at;
    }
    for (int c = 0; c < state.clusters; ++c) out[s][c] = a[c] >= 0.02 * total && a[c] > 0;
  }
  return out;
}

/// Pairs of active clusters (indices into pass.last.active) that play one
/// role in two groups of shapes: no shape holds both, and together they
/// are in more shapes than either alone. Most shapes covered first.
std::vector<std::pair<int, int>> roleSplits(const RefineState& state, const Pass& pass) {
  const std::vector<std::vector<bool>> in = presence(state, pass.labels);
  const int k = static_cast<int>(pass.last.active.size());
  std::vector<std::pair<int, std::pair<int, int>>> found;
  for (int a = 0; a < k; ++a)
    for (int b = a + 1; b < k; ++b) {
      const int ca = pass.last.active[a], cb = pass.last.active[b];
      int na = 0, nb = 0, both = 0;
      for (size_t s = 0; s < state.shapeCount; ++s) {
        na += in[s][ca];
        nb += in[s][cb];
        both += in[s][ca] && in[s][cb];
      }
      if (both == 0 && na > 0 && nb > 0) found.push_back({-(na + nb), {a, b}});
    }
  std::stable_sort(found.begin(), found.end(),
                   [](const auto& x, const auto& y) { return x.first < y.first; });
  std::vector<std::pair<int, int>> out;
  for (const auto& f : found) out.push_back(f.second);
  return out;
}

/// Split-and-merge candidates from a pass's last models, best first, at most
/// splitMergeCandidates: a lost cluster (refillShare) is refilled first, by
/// the splits of most gain; then pairs by the overlap of their posteriors,
/// each with the other cluster whose split gains the most. Unless refills
/// fill the list, one more: the first role split (roleSplits) merged, with
/// the split of most gain among the other clusters. With the context
/// (runSplitMerge's withContext), the refills alone, by the context splits.
std::vector<SplitMergeMove> rankMoves(const RefineState& state, const Pass& pass, int round, bool withContext) {
  const int k = static_cast<int>(pass.last.active.size());
  const int candidates = state.options.splitMergeCandidates;
  std::vector<SplitMergeMove> moves;
  if (k < 1) return moves;
  // A cluster that lost all its faces, or all but a few (refillShare):
  // first, splits into its id.
  int freeId = -1;
  const std::vector<double> share = areaShares(state, pass.labels);
  for (int c = 0; c < state.clusters && freeId < 0; ++c)
    if (std::find(pass.last.active.begin(), pass.last.active.end(), c) == pass.last.active.end() ||
        share[c] < state.options.refillShare)
      freeId = c;
  // With the context there are refills only.
  if (withContext && freeId < 0) return moves;
  const Eigen::MatrixXd G = withContext ? Eigen::MatrixXd() : posteriorGram(state, pass);
  const Context q = withContext ? labelContext(state, pass.labels) : Context{};
  const SplitFits fits = fitSplits(state, pass, round, q);
  // Per split cluster, once: which of its two Gaussians each face is nearer
  // (several moves often split the same cluster).
  std::vector<std::vector<Eigen::VectorXi>> componentOf(k);
  auto splitOf = [&](SplitMergeMove& move, int split) {
    move.split = pass.last.active[split];
    if (componentOf[split].empty()) {
      componentOf[split].resize(state.shapeCount);
      runOwned(
          *state.spread, state.owners,
          [&](size_t s) {
            const Eigen::MatrixXd context =
                q.empty() ? Eigen::MatrixXd() : pieceContext(state, pass.labels, s, move.split, q);
            const Eigen::MatrixXd& input = q.empty() ? state.features[s] : context;
            const Eigen::MatrixXd r = fits.two[split]->componentLogDensity(input.rowwise() - fits.offset[split].row(s));
            // 1 on the split cluster's faces nearer the second Gaussian.
            componentOf[split][s] = (r.col(1).array() > r.col(0).array() &&
                                     pass.labels[s].array() == move.split).cast<int>();
          },
          [&](size_t s, std::string& out) { bytes::putRuns(out, componentOf[split][s]); },
          [&](size_t s, bytes::Reader& in) { componentOf[split][s] = in.getRuns(); });
    }
    move.component = componentOf[split];
  };
  if (freeId >= 0) {
    std::vector<int> order;
    for (int j = 0; j < k; ++j)
      if (std::isfinite(fits.gain[j])) order.push_back(j);
    std::stable_sort(order.begin(), order.end(), [&](int x, int y) { return fits.gain[x] > fits.gain[y]; });
    for (int j : order) {
      if (static_cast<int>(moves.size()) >= candidates) return moves;
      SplitMergeMove move;
      move.into = -1;
      move.from = freeId;
      splitOf(move, j);
      moves.push_back(std::move(move));
    }
  }
  if (withContext) return moves;
  // Merge the pair (a, b), the bigger keeping its id, and split the other
  // cluster whose split gains the most; false where no cluster can split.
  auto pairMove = [&](int a, int b, SplitMergeMove& move) {
    int split = -1;
    for (int j = 0; j < k; ++j)
      if (j != a && j != b && std::isfinite(fits.gain[j]) && (split < 0 || fits.gain[j] > fits.gain[split])) split = j;
    if (split < 0) return false;
    const bool firstBigger = G(a, a) >= G(b, b);
    move.into = pass.last.active[firstBigger ? a : b];
    move.from = pass.last.active[firstBigger ? b : a];
    splitOf(move, split);
    return true;
  };
  // A role split into two groups of shapes, tried on top of the candidates.
  std::optional<SplitMergeMove> roleMove;
  for (const auto& [a, b] : roleSplits(state, pass)) {
    SplitMergeMove move;
    move.joinsRole = true;
    if (!pairMove(a, b, move)) continue;
    roleMove = std::move(move);
    break;
  }
  std::vector<std::pair<double, std::pair<int, int>>> pairs;
  for (int a = 0; a < k; ++a)
    for (int b = a + 1; b < k; ++b)
      if (G(a, a) > 0 && G(b, b) > 0) pairs.push_back({-G(a, b) / std::sqrt(G(a, a) * G(b, b)), {a, b}});
  std::sort(pairs.begin(), pairs.end());
  for (const auto& [overlap, ab] : pairs) {
    SplitMergeMove move;
    if (!pairMove(ab.first, ab.second, move)) continue;
    moves.push_back(std::move(move));
    if (static_cast<int>(moves.size()) >= candidates) break;
  }
  // The refills may have filled the list before the first pair was added.
  if (static_cast<int>(moves.size()) > candidates) moves.resize(candidates);
  if (roleMove) moves.push_back(std::move(*roleMove));
  return moves;
}

Labels applyMove(const RefineState& state, const Labels& labels, const SplitMergeMove& m) {
  Labels out = labels;
  for (size_t s = 0; s < state.shapeCount; ++s)
    for (Eigen::Index t = 0; t < out[s].size(); ++t) {
      if (m.into >= 0 && out[s][t] == m.from) out[s][t] = m.into;
      else if (out[s][t] == m.split && m.component[s][t] == 1) out[s][t] = m.from;
    }
  return out;
}

/// Per cluster, the shapes where it holds at least 2% of the area.
std::vector<int> shapesWith(const RefineState& state, const Labels& labels) {
  std::vector<int> count(state.clusters, 0);
  for (const std::vector<bool>& in : presence(state, labels))
    for (int c = 0; c < state.clusters; ++c) count[c] += in[c];
  return count;
}

/// The presence guard's measure: the sum over clusters of min(cap, shapes
/// with the cluster). With cap = the shape count it is the number of
/// (cluster, shape) pairs, which no move may lower, or clusters turn into
/// groups of shapes.
int cappedPresence(const RefineState& state, const Labels& labels, int cap) {
  int sum = 0;
  for (int n : shapesWith(state, labels)) sum += std::min(cap, n);
  return sum;
}

}  // namespace

void runSplitMerge(const RefineState& state, Pass& current, std::vector<IterationRecord>& records, bool withContext) {
  const ShareTopic topic("split-merge");
  const RefineOptions& o = state.options;
  const int candidates = o.splitMergeCandidates;
  // The presence is capped at splitMergeMinShare of the shapes (all of them for 0).
  const int cap = o.splitMergeMinShare > 0
                      ? static_cast<int>(std::ceil(o.splitMergeMinShare * static_cast<double>(state.shapeCount) - 1e-9))
                      : static_cast<int>(state.shapeCount);
  for (int round = 0; round < o.splitMergeRounds && candidates > 0; ++round) {
    if (current.records.empty()) break;
    const std::vector<SplitMergeMove> moves = rankMoves(state, current, round, withContext);
    const double energyNow = current.records.back().energy;
    const int activeNow = current.records.back().activeClusters;
    const int presenceNow = cappedPresence(state, current.labels, cap);
    // A move passes below this energy, with no fewer active clusters and no
    // lower presence; of those, the highest crease score wins, if it beats
    // the current labeling's. A repair passes without the energy test and
    // wins over the others: a refill that brings back a lost cluster
    // (refillShare), or the merge of a role split that raises the presence.
    const double required = energyNow - std::max(1e-6, o.splitMergeMinGain) * std::abs(energyNow);
    // A move whose score equals the current labeling's passes: two scores
    // within 1e-9 of each other are the same creases, summed in another
    // order (creaseScore adds each shape's sums), and the move's energy is
    // lower.
    const double creaseNow = creaseScore(state.graphs, current.labels, *state.spread);
    double bestCrease = creaseNow - 1e-9 * std::abs(creaseNow);
    std::optional<Pass> winner;
    bool winnerRepairs = false;
    const int presentNow = presentClusters(state, current.labels);
    // Every trial pass of every round gets its own seeds.
    const std::uint64_t roundSalt =
        static_cast<std::uint64_t>(round + (withContext ? o.splitMergeRounds : 0)) * 2 * static_cast<std::uint64_t>(candidates);
    for (int m = 0; m < static_cast<int>(moves.size()); ++m) {
      Pass trial = runPass(state, applyMove(state, current.labels, moves[m]), o.splitMergeIterations,
                           1 + roundSalt + static_cast<std::uint64_t>(m), withContext);
      if (trial.records.empty()) continue;
      const IterationRecord& last = trial.records.back();
      const int presenceTrial = cappedPresence(state, trial.labels, cap);
      if (last.activeClusters < activeNow || presenceTrial < presenceNow) continue;
      const double trialCrease = creaseScore(state.graphs, trial.labels, *state.spread);
      // Repairs: a refill that brings back a lost cluster, and a merge of a
      // role split that raises the presence.
      const bool repairs = (o.refillShare > 0 && moves[m].into < 0 && presentClusters(state, trial.labels) > presentNow) ||
                           (moves[m].joinsRole && presenceTrial > presenceNow);
      if (repairs) {
        if (!winnerRepairs || trialCrease > bestCrease) {
          bestCrease = trialCrease;
          winner = std::move(trial);
          winnerRepairs = true;
        }
        continue;
      }
      if (winnerRepairs) continue;
      if (last.energy < required && trialCrease > bestCrease) {
        bestCrease = trialCrease;
        winner = std::move(trial);
      }
    }
    if (!winner) break;
    current = std::move(*winner);
    records.insert(records.end(), current.records.begin(), current.records.end());
  }
}

}  // namespace coseg::refine_parts
