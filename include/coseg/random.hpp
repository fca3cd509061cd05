// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
/// \file random.hpp
/// Every random number coseg draws comes from here. The generators give the
/// same bits on every platform and standard library (std::*_distribution is
/// not specified bit for bit), and work items get their own seeds, derived
/// from the run's seed and a named salt, so that no two parallel items share
/// a generator and the result does not depend on the thread count.
#include <cmath>
#include <cstdint>
#include <random>

namespace coseg::random {

/// SplitMix64's finalizer: a bijective mix of 64 bits.
inline std::uint64_t mixSeed(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

/// The seed of item `index` of a stream seeded by `seed` (GMM fits,
/// refinement passes, restarts).
inline std::uint64_t deriveSeed(std::uint64_t seed, std::uint64_t index) {
  return mixSeed(mixSeed(seed) ^ mixSeed(index + 0x632BE59BD9B4E019ull));
}

/// The SplitMix64 stream (the patch and spectral stages' generator).
class SplitMix64 {
 public:
  explicit SplitMix64(std::uint64_t seed) : state_(seed) {}
  std::uint64_t next() {
    const std::uint64_t z = mixSeed(state_);
    state_ += 0x9E3779B97F4A7C15ull;
    return z;
  }
  /// Uniform in [0, 1), 53 random bits.
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }
  /// Uniform in [0, n), n > 0.
  std::uint64_t below(std::uint64_t n) { return next() % n; }

  /// The seed of item `index` of a run seeded with `seed`, so that per-item
  /// randomness does not depend on the order items are processed in.
  static std::uint64_t seedFor(std::uint64_t seed, std::uint64_t index) {
    SplitMix64 mix(seed ^ (0xD1B54A32D192ED03ull * (index + 1)));
    mix.next();
    return mix.next();
  }

 private:
  std::uint64_t state_;
};

/// A Mersenne Twister with portable draws (the GMM's and the synthetic
/// families' generator). The seed is used as given: mix it first where
/// neighbouring seeds must give unrelated streams.
class Random {
 public:
  explicit Random(std::uint64_t seed) : engine_(seed) {}
  /// Uniform in [0, 1), 53 random bits.
  double uniform() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  /// Log-uniform in [lo, hi), 0 < lo < hi.
  double logUniform(double lo, double hi) { return lo * std::exp(std::log(hi / lo) * uniform()); }
  bool coin() { return (engine_() >> 63) != 0; }
  /// Standard normal (Box-Muller; both draws from this generator).
  double normal() {
    double u1 = uniform();
    while (u1 <= 0.0) u1 = uniform();
    const double u2 = uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
  }
  std::uint64_t bits() { return engine_(); }

 private:
  std::mt19937_64 engine_;
};

/// Named salts: each randomized step derives its seeds with its own salt, so
/// that two steps never draw the same stream. Their values are part of what
/// a seed means: changing one changes every result at that seed.
namespace salt {
/// Restart r >= 1 of the whole set-wide run: deriveSeed(seed, kRestart + r).
constexpr std::uint64_t kRestart = 0xC0DE0000ull;
/// A split-and-merge trial pass t >= 1: deriveSeed(seed, kTrialPass + t).
constexpr std::uint64_t kTrialPass = 0x5EED0000ull;
/// The label-context pass: a trial pass with t = kContextPass.
constexpr std::uint64_t kContextPass = 0xC0417E87ull;
/// The two-Gaussian split fits of split-and-merge round r: kSplitFit + r.
constexpr std::uint64_t kSplitFit = 0x5B117ull;
/// The models of a solved set (fitSetModel): deriveSeed(seed, kSetModel).
constexpr std::uint64_t kSetModel = 0x3D0DE1ull;
/// The GMM's weighted subsampling of its rows.
constexpr std::uint64_t kGmmSubsample = 0x5A3B1Eull;
/// The GMM's EM restart r: kGmmRestart + r.
constexpr std::uint64_t kGmmRestart = 1;
/// The fixed start vectors of the spectral solver's block iteration, round r:
/// SplitMix64(kSpectralStart + r) (not seeded by the run: the eigenvectors
/// do not depend on it).
constexpr std::uint64_t kSpectralStart = 0x5EEDull;
/// The choice of k's subset r of shapes (cluster_count.hpp): kClusterCount + r.
constexpr std::uint64_t kClusterCount = 0xC0047000ull;
}  // namespace salt

}  // namespace coseg::random
