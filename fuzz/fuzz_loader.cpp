// SPDX-License-Identifier: GPL-3.0-or-later
// libFuzzer target for one mesh reader (docs/robustness.md): the input is the
// contents of a file of the format COSEG_FUZZ_FORMAT (".off", ".ply", ...),
// parsed from memory by parseMesh as loadMesh parses a file. A reader may
// accept the input or throw a coseg::Error; anything else (a crash, a
// sanitizer report, another exception, a mesh that breaks its own
// invariants) is a bug.
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <cstdio>
#include <string>

#include "coseg/errors.hpp"
#include "coseg/mesh.hpp"

#ifndef COSEG_FUZZ_FORMAT
#error "define COSEG_FUZZ_FORMAT, e.g. \".off\""
#endif

namespace {

[[noreturn]] void broken(const char* what) {
  std::fprintf(stderr, "fuzz_loader: mesh invariant broken: %s\n", what);
  std::abort();
}

/// What every loaded mesh must satisfy (mesh.hpp).
void checkMesh(const coseg::Mesh& m) {
  if (m.V.cols() != 3 || m.F.cols() != 3) broken("V and F must have 3 columns");
  if (m.triangleCount() < 1) broken("no triangle");
  if (m.inputFaceCount < 1 || m.inputFaceCount > m.triangleCount()) broken("inputFaceCount");
  if (m.inputFace.size() != m.F.rows()) broken("inputFace size");
  if (!m.V.allFinite()) broken("non-finite vertex");
  for (Eigen::Index t = 0; t < m.F.rows(); ++t) {
    for (int c = 0; c < 3; ++c)
      if (m.F(t, c) < 0 || m.F(t, c) >= m.V.rows()) broken("triangle index out of range");
    if (m.inputFace[t] < 0 || m.inputFace[t] >= m.inputFaceCount) broken("inputFace out of range");
    if (t > 0 && m.inputFace[t] < m.inputFace[t - 1]) broken("inputFace not in input order");
  }
}

#ifdef COSEG_FUZZ_STL_BINARY
/// The input with the triangle count of a binary STL header made to match
/// its size, so that mutations of the records reach the binary reader.
std::string withStlCount(std::string data) {
  if (data.size() < 84) return data;
  const uint32_t n = static_cast<uint32_t>((data.size() - 84) / 50);
  data.resize(84 + 50ull * n);
  std::memcpy(data.data() + 80, &n, 4);
  return data;
}
#endif

#ifdef COSEG_FUZZ_GLB
/// The input with the total length of the GLB header made to match its size.
std::string withGlbLength(std::string data) {
  if (data.size() < 12) return data;
  const uint32_t n = static_cast<uint32_t>(data.size());
  std::memcpy(data.data() + 8, &n, 4);
  return data;
}
#endif

void parse(const std::string& data) {
  try {
    checkMesh(coseg::parseMesh(data, COSEG_FUZZ_FORMAT, "fuzz"));
  } catch (const coseg::Error&) {
    // A rejected input: what the readers are for.
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* bytes, size_t size) {
  const std::string data(reinterpret_cast<const char*>(bytes), size);
  parse(data);
#ifdef COSEG_FUZZ_STL_BINARY
  if (size >= 84) parse(withStlCount(data));
#endif
#ifdef COSEG_FUZZ_GLB
  if (size >= 12) parse(withGlbLength(data));
#endif
  return 0;
}
