# engine: pure, single-threaded, deterministic maths, in five libraries that depend one way
# (docs/architecture.md):
#
#   numeric    seeded random numbers                                     (header-only)
#   fuzzy      fuzzy models and their learning                           <- numeric
#   plant      the simulated electro-hydraulic actuator                  <- numeric
#   control    the signal vocabulary, the control-law interface and laws <- fuzzy
#   training   the training stage: closed-loop records, model extraction <- fuzzy, plant, control
#
# No threads, no I/O on the fast path. Each library sees only the headers of what it links.
ehlc_library(numeric INTERFACE)

ehlc_library(fuzzy
  SOURCES partition.cpp rule_base.cpp online_learner.cpp extraction.cpp completion.cpp persistence.cpp
  PUBLIC ehlc::numeric Eigen3::Eigen
  PRIVATE ZLIB::ZLIB
  HOT)

ehlc_library(plant
  SOURCES actuator.cpp dead_zone.cpp
  PUBLIC ehlc::numeric Eigen3::Eigen
  HOT)

ehlc_library(control
  SOURCES reference.cpp move_profile.cpp profile_table.cpp compensation.cpp
  PUBLIC ehlc::fuzzy
  HOT)

ehlc_library(training
  SOURCES closed_loop.cpp training.cpp datasets.cpp
  PUBLIC ehlc::fuzzy ehlc::plant ehlc::control)
