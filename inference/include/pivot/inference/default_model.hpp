// The precondition model pivot ships (inference/models/README.md): the default of the main job,
// `pivot run` and `pivot serve`, found at run time (logs/data_dir.hpp, docs/install.md).
#pragma once

#include <string>

namespace pivot::inference {

// Its weight file: share/pivot/models/ of an installed pivot (or of $PIVOT_DATA_DIR when set),
// inference/models/ of the source tree in a build tree. Not checked for existence: loading it
// reports a missing file with this path.
[[nodiscard]] std::string default_model_path();

}  // namespace pivot::inference
