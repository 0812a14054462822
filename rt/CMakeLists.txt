# rt: the real-time runtime, generic over a control law (ehlc/control/law.h) and a plant
# boundary (boundary.h): fast control thread, slow learner, lock-free snapshot exchange,
# logical-time activation, loop statistics, real-time setup. It links the control library for
# the signal vocabulary and the law interface only; it cannot see the simulator, the
# experiments, files or DDS.
find_package(Threads REQUIRED)
ehlc_library(rt
  SOURCES clock.cpp config.cpp doorbell.cpp loop_stats.cpp process_setup.cpp realtime_setup.cpp safety.cpp
    wake_word.cpp
  PUBLIC ehlc::control Threads::Threads)
