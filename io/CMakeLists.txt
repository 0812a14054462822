# io: the ehlc program's outer layer: plant adapters behind the runtime's boundary (the
# simulated actuator now, DDS next), scenario files and their validation, the experiments and
# their metrics, telemetry, figures (io/plots/), the results table and the command line.
find_package(CLI11 REQUIRED)
find_package(tomlplusplus REQUIRED)
find_package(nlohmann_json 3 REQUIRED)

# The default scenario is compiled in, so `ehlc run` works from any directory.
set(EHLC_DEFAULT_SCENARIO fig23-25-incomplete-sine)
set(_scenario_file ${PROJECT_SOURCE_DIR}/scenarios/${EHLC_DEFAULT_SCENARIO}.toml)
file(READ ${_scenario_file} EHLC_DEFAULT_SCENARIO_TEXT)
set(_plant_file ${PROJECT_SOURCE_DIR}/scenarios/plant/lab-rig.toml)
file(READ ${_plant_file} EHLC_DEFAULT_PLANT_TEXT)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${_scenario_file} ${_plant_file})
configure_file(embedded_scenarios.h.in ${CMAKE_CURRENT_BINARY_DIR}/generated/embedded_scenarios.h @ONLY)
# The loopback DDS configuration, compiled in: the default where CYCLONEDDS_URI is unset.
set(_dds_config_file ${CMAKE_CURRENT_SOURCE_DIR}/dds/loopback.xml)
file(READ ${_dds_config_file} EHLC_DDS_LOOPBACK_XML)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${_dds_config_file})
# Cyclone's DDS Security plugins (docs/security.md): loaded by Cyclone with dlopen from the path
# in the configuration, so the full path is found here. Debian's libddsc0debian puts them in a
# directory of their own, beside libddsc; without them a secured domain is refused with that said,
# and the security tests skip.
set(EHLC_DDS_SECURITY_FOUND ON)
foreach(_plugin auth ac crypto)
  string(TOUPPER "${_plugin}" _upper)
  find_library(EHLC_DDS_SECURITY_${_upper}_LIBRARY NAMES dds_security_${_plugin}
               HINTS /usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}/libddsc0debian /usr/lib/libddsc0debian)
  if(EHLC_DDS_SECURITY_${_upper}_LIBRARY)
    set(EHLC_DDS_SECURITY_${_upper} "${EHLC_DDS_SECURITY_${_upper}_LIBRARY}")
  else()
    set(EHLC_DDS_SECURITY_${_upper} "")
    set(EHLC_DDS_SECURITY_FOUND OFF)
  endif()
endforeach()
if(EHLC_DDS_SECURITY_FOUND)
  message(STATUS "DDS Security plugins: ${EHLC_DDS_SECURITY_AUTH}, ${EHLC_DDS_SECURITY_AC}, ${EHLC_DDS_SECURITY_CRYPTO}")
else()
  message(STATUS "DDS Security plugins: not found (libdds_security_auth, _ac, _crypto): EHLC_DDS_SECURITY will be "
                 "refused and the security tests skip")
endif()
set(EHLC_DDS_SECURITY_FOUND ${EHLC_DDS_SECURITY_FOUND} PARENT_SCOPE)
configure_file(embedded_dds.h.in ${CMAKE_CURRENT_BINARY_DIR}/generated/embedded_dds.h @ONLY)

ehlc_library(io
  SOURCES config.cpp text_file.cpp output_dir.cpp plant_config.cpp scenario.cpp engine_demo.cpp
          experiment.cpp control_spec.cpp experiment_control.cpp experiment_model.cpp experiment_characteristic.cpp
          progress.cpp metrics.cpp telemetry.cpp results.cpp sweep.cpp plant_characterisation.cpp control_driver.cpp
          model_file.cpp plot_script.cpp compensation_runtime.cpp dds.cpp dds_topics.cpp dds_echo.cpp dds_link.cpp
          dds_controller.cpp plant_link.cpp plant_node.cpp control_run.cpp dds_record.cpp axis_safety.cpp
          axis_session.cpp dds_axis.cpp doctor.cpp latency_bench.cpp memory_budget.cpp checkpoint.cpp
          dds_security.cpp dds_exposure.cpp drive_limits.cpp
  PUBLIC ehlc::rt ehlc::training ehlc::plant ehlc::control ehlc::fuzzy ehlc::idl
         tomlplusplus::tomlplusplus nlohmann_json::nlohmann_json
  NO_HEADER_CHECKS)
target_include_directories(ehlc_io PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
# The library in two translation units: its files share nlohmann::json, toml++ and the DDS
# headers, which each would parse again (it halves the build's time, and clang-tidy's: the lint
# runs on these translation units, its diagnostics in each source file they include).
set_target_properties(ehlc_io PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 20)
# clang-tidy takes a translation unit's configuration from its main file's folder: the unity
# files' (build/lint/io/CMakeFiles/...) find io's checks here, and the project's above it.
if(EHLC_LINT)
  configure_file(.clang-tidy ${CMAKE_CURRENT_BINARY_DIR}/.clang-tidy COPYONLY)
endif()

# The command line: main.cpp and one file per command, over the library.
add_executable(ehlc src/cli/main.cpp src/cli/run_command.cpp src/cli/results_command.cpp src/cli/model_command.cpp
                    src/cli/plant_command.cpp src/cli/control_command.cpp src/cli/topics_command.cpp
                    src/cli/echo_command.cpp src/cli/plant_node_command.cpp src/cli/record_command.cpp
                    src/cli/plot_command.cpp src/cli/axis_command.cpp src/cli/doctor_command.cpp
                    src/cli/bench_command.cpp src/cli/sweep_command.cpp src/cli/realtime_options.cpp)
target_include_directories(ehlc PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
# Plot scripts are run from the source tree (EHLC_PLOT_DIR in the environment overrides).
target_compile_definitions(ehlc PRIVATE EHLC_PLOT_DIR="${CMAKE_CURRENT_SOURCE_DIR}/plots")
target_link_libraries(ehlc PRIVATE ehlc::io CLI11::CLI11 ehlc::build_flags)
# One translation unit for the command files: each parses CLI11 and the io headers, about 20 s
# apiece (for the compiler and for clang-tidy); together once.
set_target_properties(ehlc PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 0)
# The program sits at the top of the build tree: build/release/ehlc.
set_target_properties(ehlc PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
