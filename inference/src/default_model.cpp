// The shipped model's path at run time (default_model.hpp).
#include "pivot/inference/default_model.hpp"

#include "pivot/logs/data_dir.hpp"

namespace pivot::inference {

std::string default_model_path() {
  return logs::data_dir("models", PIVOT_SOURCE_MODEL_DIR) + "/" + PIVOT_DEFAULT_MODEL_FILE;
}

}  // namespace pivot::inference
