// Where pivot's data files (the Panda's URDF, the shipped model, the schemas) are found at run
// time: under the install prefix's share/pivot when pivot is installed, else beside the sources
// the build was configured from (docs/install.md).
#pragma once

#include <string>
#include <string_view>

namespace pivot::logs {

// The installed data folder (<prefix>/share/pivot, holding sim/, models/, proto/ and idl/), or ""
// when there is none: $PIVOT_DATA_DIR when it is set and not empty (taken as it is, so that a
// wrong value shows in the error of the file then not found), else <folder of the running
// executable>/../share/pivot when that is a folder.
[[nodiscard]] std::string installed_data_dir();

// The folder `part` ("sim", "models") of installed_data_dir(), or `build_tree_dir` where there is
// no installed data folder (a program run from the build tree; a host program that embeds pivot
// and sets no PIVOT_DATA_DIR).
[[nodiscard]] std::string data_dir(std::string_view part, std::string_view build_tree_dir);

}  // namespace pivot::logs
