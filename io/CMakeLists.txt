# io: the ehlc program's outer layer, in rooms of one idea each (docs/architecture.md), each a
# library whose public headers are io/<room>/include/ehlc/io/<room>/ and whose dependencies point
# one way (tests/lint/check_layers.py holds the table):
#
#   base         text files, output directories, config tables, progress, plot scripts, child
#                processes, the stop flag and signals, the real-time report
#   files        what a run reads and writes: plant files, names of every enum, metrics,
#                telemetry, checkpoints, model files, drive limits, safety limits, memory budget
#   rig          the local rig: the simulated plant behind the runtime's boundary, the
#                compensation law's runtime, the default compensator, `ehlc control`'s run
#   dds          Cyclone DDS's thin face, topics, QoS, security, the exposure check, the
#                transport, the rings and the I/O thread
#   experiments  scenario files and their experiments (control, model, characteristic, the paper
#                profile's stability), the results table, the sweep, the plant's
#                characteristic
#   nodes        the controller node, the plant node, the recorder, echo, the axis session
#   service      the controller as a service (`ehlc serve`): segments, checkpoints, systemd
#   tools        the doctor and the latency benchmark
#   cli          the ehlc program: main and one file per command (CLI11 is seen here only)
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


ehlc_library(io_base DIR ${CMAKE_CURRENT_SOURCE_DIR}/base HEADERS io/base
  SOURCES config.cpp text_file.cpp output_dir.cpp progress.cpp plot_script.cpp stop.cpp process.cpp realtime_report.cpp
          parallel.cpp
  PUBLIC ehlc::rt tomlplusplus::tomlplusplus nlohmann_json::nlohmann_json)

ehlc_library(io_files DIR ${CMAKE_CURRENT_SOURCE_DIR}/files HEADERS io/files
  SOURCES plant_config.cpp metrics.cpp telemetry.cpp memory_budget.cpp checkpoint.cpp model_file.cpp
          drive_limits.cpp axis_safety.cpp
  PUBLIC ehlc::io_base ehlc::training ehlc::control ehlc::plant ehlc::fuzzy ehlc::rt)
target_include_directories(ehlc_io_files PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)

ehlc_library(io_rig DIR ${CMAKE_CURRENT_SOURCE_DIR}/rig HEADERS io/rig
  SOURCES compensation_runtime.cpp local_rig.cpp local_run.cpp
  PUBLIC ehlc::io_files)

ehlc_library(io_dds DIR ${CMAKE_CURRENT_SOURCE_DIR}/dds HEADERS io/dds
  SOURCES api.cpp topics.cpp security.cpp exposure.cpp transport.cpp io_pump.cpp
  PUBLIC ehlc::io_files ehlc::idl)
target_include_directories(ehlc_io_dds PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)

ehlc_library(io_experiments DIR ${CMAKE_CURRENT_SOURCE_DIR}/experiments HEADERS io/experiments
  SOURCES experiment.cpp scenario.cpp engine_demo.cpp control_plan.cpp control_experiment.cpp run_outputs.cpp
          model_experiment.cpp characteristic_experiment.cpp stability_experiment.cpp plant_characterisation.cpp
          results.cpp results_table.cpp results_targets.cpp results_comparisons.cpp results_stability.cpp sweep.cpp
  PUBLIC ehlc::io_rig)
target_include_directories(ehlc_io_experiments PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)

ehlc_library(io_nodes DIR ${CMAKE_CURRENT_SOURCE_DIR}/nodes HEADERS io/nodes
  SOURCES controller_node.cpp controller_binding.cpp controller_watch.cpp controller_publish.cpp node_participant.cpp
          remote_plant.cpp
          plant_node.cpp plant_runs.cpp plant_streams.cpp plant_drive.cpp plant_stepped.cpp plant_realtime.cpp
          plant_summary.cpp
          recorder.cpp recorded_run.cpp run_router.cpp run_writer.cpp
          echo.cpp axis_session.cpp axis_client.cpp
  PUBLIC ehlc::io_dds ehlc::io_experiments)

ehlc_library(io_service DIR ${CMAKE_CURRENT_SOURCE_DIR}/service HEADERS io/service
  SOURCES service.cpp checkpoint_dir.cpp local_axis.cpp served_run.cpp dds_axis.cpp notify.cpp recorder.cpp
    recording.cpp
  PUBLIC ehlc::io_nodes)
# systemd's notify protocol (service/notify.h): Debian's libsystemd-dev.
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBSYSTEMD REQUIRED IMPORTED_TARGET libsystemd)
target_link_libraries(ehlc_io_service PRIVATE PkgConfig::LIBSYSTEMD)

ehlc_library(io_tools DIR ${CMAKE_CURRENT_SOURCE_DIR}/tools HEADERS io/tools
  SOURCES doctor.cpp doctor_machine.cpp doctor_cpus.cpp doctor_irqs.cpp doctor_process.cpp doctor_memory.cpp
          latency_bench.cpp latency_work_dir.cpp latency_load.cpp latency_ours.cpp latency_dds.cpp
          latency_cyclictest.cpp latency_json.cpp latency_tables.cpp
  PUBLIC ehlc::io_nodes)

# The whole of io, for the tests and benchmarks that use several rooms.
add_library(ehlc_io INTERFACE)
target_link_libraries(ehlc_io INTERFACE ehlc::io_tools ehlc::io_service)
add_library(ehlc::io ALIAS ehlc_io)

# Each room in one translation unit where it has several files: they share nlohmann::json,
# toml++ and the DDS headers, which each would parse again (it halves the build's time, and
# clang-tidy's: the lint runs on these translation units, its diagnostics in each source file
# they include).
foreach(_room base files rig dds experiments nodes service tools)
  set_target_properties(ehlc_io_${_room} PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 0)
endforeach()
# clang-tidy takes a translation unit's configuration from its main file's folder: the unity
# files' (build/lint/io/CMakeFiles/...) find io's checks here, and the project's above it.
if(EHLC_LINT)
  configure_file(.clang-tidy ${CMAKE_CURRENT_BINARY_DIR}/.clang-tidy COPYONLY)
endif()

# The command line: main.cpp and one file per command, over the library.
add_executable(ehlc cli/main.cpp cli/run_command.cpp cli/results_command.cpp cli/model_command.cpp
                    cli/plant_command.cpp cli/control_command.cpp cli/topics_command.cpp
                    cli/echo_command.cpp cli/plant_node_command.cpp cli/record_command.cpp
                    cli/plot_command.cpp cli/axis_command.cpp cli/doctor_command.cpp
                    cli/bench_command.cpp cli/sweep_command.cpp cli/serve_command.cpp cli/realtime_options.cpp)
target_include_directories(ehlc PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
# Plot scripts are run from the source tree (EHLC_PLOT_DIR in the environment overrides).
target_compile_definitions(ehlc PRIVATE EHLC_PLOT_DIR="${CMAKE_CURRENT_SOURCE_DIR}/plots")
target_link_libraries(ehlc PRIVATE ehlc::io CLI11::CLI11 ehlc::build_flags)
# One translation unit for the command files: each parses CLI11 and the io headers, about 20 s
# apiece (for the compiler and for clang-tidy); together once.
set_target_properties(ehlc PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 0)
# The program sits at the top of the build tree: build/release/ehlc.
set_target_properties(ehlc PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
