// SPDX-License-Identifier: GPL-3.0-or-later
// Debian's tinygltf compiled from its header, for the fuzz build only
// (CMakeLists.txt, COSEG_BUILD_FUZZ): the same code as libtinygltf.so, with
// the fuzz build's coverage and sanitizers. The README.Debian of
// libtinygltf-dev describes this way of building it.
#define TINYGLTF_IMPLEMENTATION
#include <tiny_gltf.h>
