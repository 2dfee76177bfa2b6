#pragma once
/// The loopbench version, from one place: the project version of the top CMakeLists.txt and the
/// git commit the binary was built from (one header generated at build time,
/// bench/core/version_header.cmake).

#include <string>

namespace lb {

/// "<project version> (git <commit>)", e.g. "0.2.0 (git 41a1285)": the commit is
/// `git describe --always --dirty` of the source tree when built from a git checkout (a
/// "-dirty" suffix: built with uncommitted changes), "unknown" otherwise. What --version prints
/// after "loopbench " and what every JSON output records as "loopbench_version".
std::string LoopbenchVersion();

}  // namespace lb
