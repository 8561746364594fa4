# pivot_train: the precondition dataset (MCAP shards of pivot.PreconditionSample), the generated
# dataset, metrics and plots, and the libtorch model, training loop and export (docs/training.md).
# libtorch comes from Debian (libtorch-dev); its headers stay inside torch_model.cpp, trainer.cpp,
# the training tests and the libtorch benchmark.
find_package(Torch REQUIRED GLOBAL)  # GLOBAL: pivot and the tests link it from other folders

add_library(pivot_train STATIC
  src/dataset.cpp
  src/synthetic.cpp
  src/prepare.cpp
  src/metrics.cpp
  src/torch_model.cpp
  src/trainer.cpp
)
target_include_directories(pivot_train PUBLIC include)
target_link_libraries(pivot_train
  PUBLIC pivot_logs pivot_inference torch
  PRIVATE pivot_schemas pivot_sim)
pivot_target_defaults(pivot_train)
