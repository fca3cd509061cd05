// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
/// \file version.hpp
/// Which coseg this is, as `coseg --version` and Python's
/// `coseg.__version__` and `coseg.__commit__` say. Its own small library
/// (coseg_version, in coseg::core), generated at every build.

namespace coseg {

/// The release, "MAJOR.MINOR.PATCH" (CMakeLists.txt's project version).
const char* version();

/// The git commit the library was built from: 12 hex digits, with "-dirty"
/// when tracked files differed from it; "unknown" outside a git checkout.
/// Taken at build time, so a rebuild after a commit reports the new one.
const char* gitCommit();

}  // namespace coseg
