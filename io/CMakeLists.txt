# io: the command line (and, with the DDS work, plant I/O and telemetry).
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

add_library(ehlc_io STATIC src/config.cpp src/engine_demo.cpp src/plant_config.cpp src/plant_command.cpp
                           src/control_command.cpp src/metrics.cpp src/experiment.cpp src/experiment_control.cpp src/experiment_model.cpp
                           src/results.cpp src/plot_script.cpp)
add_library(ehlc::io ALIAS ehlc_io)
target_include_directories(ehlc_io PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(ehlc_io PUBLIC ehlc::rt ehlc::engine tomlplusplus::tomlplusplus nlohmann_json::nlohmann_json
                      PRIVATE ehlc::build_flags)

add_executable(ehlc src/main.cpp)
target_include_directories(ehlc PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
# Plot scripts are run from the source tree (EHLC_PLOT_DIR in the environment overrides).
target_compile_definitions(ehlc PRIVATE EHLC_PLOT_DIR="${CMAKE_CURRENT_SOURCE_DIR}/plots")
target_link_libraries(ehlc PRIVATE ehlc::io CLI11::CLI11 ehlc::build_flags)
# The program sits at the top of the build tree: build/release/ehlc.
set_target_properties(ehlc PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
