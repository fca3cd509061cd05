// SPDX-License-Identifier: GPL-3.0-or-later
// The page's own files (the repository's label/ folder), built into coseg.
#pragma once

#include <string>

namespace coseg::label {

/// The contents of label/<name> as built in, or "" when there is none.
std::string pageFile(const std::string& name);

}  // namespace coseg::label
