# rt: the real-time runtime: fast control thread, slow learner, lock-free snapshot exchange,
# scheduling setup. Knows nothing of DDS.
find_package(Threads REQUIRED)
add_library(ehlc_rt src/loop_stats.cpp src/realtime_setup.cpp src/runtime.cpp)
add_library(ehlc::rt ALIAS ehlc_rt)
target_include_directories(ehlc_rt PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(ehlc_rt PUBLIC ehlc::engine Threads::Threads PRIVATE ehlc::build_flags)
