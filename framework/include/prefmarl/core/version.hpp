#pragma once

namespace prefmarl {
// The framework's version, e.g. "0.1.0".
const char* VersionString();
}  // namespace prefmarl
