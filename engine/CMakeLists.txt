# engine: the fuzzy models, their learning, the controllers and the simulated actuator.
# Pure, single-threaded, deterministic; no threads, no I/O on the hot path.
add_library(ehlc_engine
  src/partition.cpp
  src/rule_base.cpp
  src/online_learner.cpp
  src/extraction.cpp
  src/completion.cpp
  src/persistence.cpp
  src/datasets.cpp
  src/actuator.cpp
  src/plant_experiments.cpp
  src/training.cpp)
add_library(ehlc::engine ALIAS ehlc_engine)
target_include_directories(ehlc_engine PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(ehlc_engine PUBLIC Eigen3::Eigen PRIVATE ZLIB::ZLIB ehlc::build_flags)
target_compile_options(ehlc_engine PRIVATE $<$<NOT:$<CONFIG:Debug>>:-O3>)
