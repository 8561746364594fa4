// The build's identity, written into every run log's pivot.RunInfo (build_info.cpp.in, filled in
// when CMake configures).
#pragma once

namespace pivot::tools {

struct BuildInfo {
  const char* version;     // the project's version ("0.1.0")
  const char* compiler;    // CMake's compiler id and version ("GNU 12.2.0")
  const char* build_type;  // CMAKE_BUILD_TYPE ("RelWithDebInfo"; "" when none)
  const char* git_commit;  // HEAD when CMake configured (a commit reconfigures); "" without git
};

[[nodiscard]] const BuildInfo& build_info();

}  // namespace pivot::tools
