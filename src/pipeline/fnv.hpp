// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// FNV-1a, 64 bits: the pipeline's keys (the descriptor cache's, a
// checkpoint's run.key). Not cryptographic: it tells states apart.
#include <cstddef>
#include <cstdint>
#include <string>

namespace coseg::fnv {

constexpr std::uint64_t kOffset = 1469598103934665603ull;

inline std::uint64_t hash(const char* data, size_t size, std::uint64_t h = kOffset) {
  for (size_t i = 0; i < size; ++i) {
    h ^= static_cast<unsigned char>(data[i]);
    h *= 1099511628211ull;
  }
  return h;
}

inline std::uint64_t hash(const std::string& bytes, std::uint64_t h = kOffset) { return hash(bytes.data(), bytes.size(), h); }

}  // namespace coseg::fnv
