# The tests mirror the source folders: fuzzy/, plant/, control/, training/, rt/, and io/<room>/
# for io's rooms (GoogleTest suites; io/cli/ the command line end to end, io/nodes/ the DDS
# nodes as processes too), golden/ (the command streams of every shipped scenario, bit for bit),
# fuzz/ (everything that parses input) and lint/ (the static checks); lib.sh is the shell tests'
# shared preamble. The io suites are four executables by what they need, not by room: io (no
# DDS, every preset), experiment (the experiments at length), dds (DDS on loopback) and nodes
# (the nodes and the fast thread over DDS).
if(NOT EHLC_BUILD_TESTS)
  add_subdirectory(fuzz)  # fuzzers only
  return()
endif()
find_package(GTest REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(FUZZYLITE REQUIRED IMPORTED_TARGET fuzzylite)
include(GoogleTest)

# Test support: the allocation-counting guard (replaces the allocator of the test executable).
add_library(ehlc_test_support STATIC support/alloc_guard.cpp)
target_link_libraries(ehlc_test_support PRIVATE ehlc::build_flags)

# ehlc_test(<name> SOURCES ... LIBS ... [GUARD] [TIMED] [TIMEOUT s] [PROPERTIES ...]): one
# GoogleTest executable per folder. GUARD links the allocation guard whole (nothing calls its
# replacements by name); PROPERTIES are more test properties of each of its tests.
# The test files are compiled at -Og in the optimised builds, half the time of -O2 (the io tests:
# 17 s against 34 s here), against libraries built as the preset builds them; TIMED keeps the
# preset's level for the tests whose timing is the point (the fast thread's loop, instantiated
# in them: rt/, io/nodes/). The command streams are the same bits at any level (golden/).
function(ehlc_test name)
  cmake_parse_arguments(T "GUARD;TIMED" "TIMEOUT" "SOURCES;LIBS;PROPERTIES" ${ARGN})
  add_executable(ehlc_${name}_tests ${T_SOURCES})
  target_link_libraries(ehlc_${name}_tests PRIVATE ${T_LIBS} ehlc::build_flags GTest::gtest_main)
  if(NOT T_TIMED)
    target_compile_options(ehlc_${name}_tests PRIVATE $<$<CONFIG:Release,RelWithDebInfo>:-Og>)
  endif()
  if(T_GUARD)
    target_link_libraries(ehlc_${name}_tests PRIVATE "$<LINK_LIBRARY:WHOLE_ARCHIVE,ehlc_test_support>")
  endif()
  target_compile_definitions(ehlc_${name}_tests PRIVATE EHLC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  # One translation unit per folder: the test files share their heavy headers (GoogleTest,
  # Eigen, the io headers), which each would parse again; it halves the tests' build time.
  set_target_properties(ehlc_${name}_tests PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 0)
  if(NOT T_TIMEOUT)
    set(T_TIMEOUT 300)
  endif()
  gtest_discover_tests(ehlc_${name}_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT ${T_TIMEOUT} ${T_PROPERTIES})
endfunction()

# ThreadSanitizer looks for races: the TSan preset builds and runs the tests of code that runs on
# more than one thread (rt/, io/, the signal and real-time command lines), not those of the
# engine, which is single-threaded by design (fuzzy/, plant/, control/, training/: no test there
# starts a thread), nor the command lines about files and input (cli.EndToEnd, cli.Edge,
# cli.Outputs), whose threads are the runtime's, raced by rt/'s tests. It saves a minute of CI.
set(EHLC_THREADED_ONLY OFF)
if(EHLC_SANITIZE STREQUAL "thread")
  set(EHLC_THREADED_ONLY ON)
endif()
if(NOT EHLC_THREADED_ONLY)
  ehlc_test(fuzzy GUARD
    SOURCES fuzzy/partition_test.cpp fuzzy/rule_base_test.cpp fuzzy/extraction_test.cpp fuzzy/online_learner_test.cpp
            fuzzy/feedback_error_test.cpp fuzzy/persistence_test.cpp fuzzy/fuzzylite_oracle_test.cpp
            fuzzy/realtime_test.cpp
    LIBS ehlc::fuzzy PkgConfig::FUZZYLITE)
  ehlc_test(plant SOURCES plant/actuator_test.cpp LIBS ehlc::plant ehlc::training)
  ehlc_test(control GUARD SOURCES control/reference_test.cpp control/reference_kinds_test.cpp control/compensation_test.cpp LIBS ehlc::control ehlc::plant)
  ehlc_test(training SOURCES training/training_test.cpp LIBS ehlc::training)
endif()
ehlc_test(rt GUARD TIMED
  SOURCES rt/activation_test.cpp rt/runtime_test.cpp rt/custom_law_test.cpp rt/serial_cycle_test.cpp
          rt/snapshot_stress_test.cpp rt/safety_test.cpp rt/process_setup_test.cpp rt/service_guard_test.cpp
          rt/thread_names_test.cpp rt/wake_word_test.cpp
  LIBS ehlc::rt ehlc::io)
# DDS on loopback, each test binary on a domain id of its own (this table) with the shipped
# loopback configuration. Debian's libddsc is not built with sanitizers, so the TSan preset
# leaves the DDS tests out (it would report Cyclone's own synchronisation).
set(EHLC_DDS_DOMAIN_LOOPBACK_TEST 61)  # and up: loopback 61, discovery 62, topics 63, echo 65
set(EHLC_DDS_DOMAIN_CLI_TOPICS 64)
set(EHLC_DDS_DOMAIN_CLI_ECHO 66)
set(EHLC_DDS_DOMAIN_NODES_STEPPED 67)
set(EHLC_DDS_DOMAIN_NODES_TWO_AXES 68)
set(EHLC_DDS_DOMAIN_NODES_DDSPERF 69)
set(EHLC_DDS_DOMAIN_NODES_LOSS 72)
set(EHLC_DDS_DOMAIN_NODES_GUARD 73)
set(EHLC_DDS_DOMAIN_NODES_REFUSALS 74)
set(EHLC_DDS_DOMAIN_NODES_SETPOINT 75)
set(EHLC_DDS_DOMAIN_NODES_KILL 76)
set(EHLC_DDS_DOMAIN_NODES_ENABLE 77)
set(EHLC_DDS_DOMAIN_NODES_STALL 89)
set(EHLC_DDS_DOMAIN_NODES_EXPOSURE 96)
set(EHLC_DDS_DOMAIN_CLI_RECORD_STEPPED 70)
set(EHLC_DDS_DOMAIN_CLI_RECORD_REALTIME 71)
# 78: bench.latency.Smoke's run over DDS, 86: bench.soak.Short (bench/CMakeLists.txt)
set(EHLC_DDS_DOMAIN_NODES_INTRUDER 79)
# DDS Security (io/dds/security_test.cpp): 80 on the wire, 80-84 the process's domains mapped onto it.
set(EHLC_DDS_DOMAIN_SECURITY_TEST 80)
set(EHLC_DDS_DOMAIN_SECURITY_NODES 85)
set(EHLC_DDS_DOMAIN_SECURITY_STATE_INTRUDER 88)
set(EHLC_DDS_DOMAIN_SECURITY_HOSTS 105)  # in network namespaces of its own: nothing else on its wire
# The trust boundary (io/nodes/trust_test.cpp, issue 26): one domain a test.
set(EHLC_DDS_DOMAIN_STATES_STEPPED 90)
set(EHLC_DDS_DOMAIN_STATES_REALTIME 91)
set(EHLC_DDS_DOMAIN_STATES_NAN 92)
set(EHLC_DDS_DOMAIN_STATES_REBIND 93)
set(EHLC_DDS_DOMAIN_STATES_TWO_PLANTS 97)
set(EHLC_DDS_DOMAIN_DRIVE_RUNAWAY 94)
set(EHLC_DDS_DOMAIN_DRIVE_COMMANDS 95)
set(EHLC_DDS_DOMAIN_DRIVE_SEQUENCE 98)
set(EHLC_DDS_DOMAIN_DRIVE_SLOW_END 101)
set(EHLC_DDS_DOMAIN_DRIVE_REST_MOVE 102)
set(EHLC_DDS_DOMAIN_STEPPED_AGAIN 103)
# The service (tests/io/cli/serve_test.sh, issue 29).
set(EHLC_DDS_DOMAIN_CLI_SERVE_HOUR 99)
set(EHLC_DDS_DOMAIN_CLI_SERVE_RESTART 100)
# The plant node's --rt and --require-rt (tests/io/cli/realtime_test.sh, issue 30).
set(EHLC_DDS_DOMAIN_CLI_REALTIME_PLANT 104)
if(NOT EHLC_SANITIZE STREQUAL "thread")
  # The test PKI of the security tests (docs/security.md), made once per ctest run by the
  # script, as a fixture: each test process would otherwise make its own (a dozen openssl runs).
  # A test binary run by hand, without EHLC_TEST_SECURITY_PKI, makes its own.
  set(_pki ${CMAKE_CURRENT_BINARY_DIR}/security-pki)
  add_test(NAME dds.Security.pki COMMAND ${PROJECT_SOURCE_DIR}/security/make_test_pki.sh ${_pki} 1)
  add_test(NAME dds.Security.pki.remove COMMAND ${CMAKE_COMMAND} -E rm -rf ${_pki})
  set_tests_properties(dds.Security.pki PROPERTIES FIXTURES_SETUP ehlc_security_pki TIMEOUT 60)
  set_tests_properties(dds.Security.pki.remove PROPERTIES FIXTURES_CLEANUP ehlc_security_pki)
  ehlc_test(dds SOURCES io/dds/loopback_test.cpp io/dds/discovery_test.cpp io/dds/topics_test.cpp io/nodes/echo_test.cpp
                        io/dds/security_test.cpp
            LIBS ehlc::io TIMEOUT 60
            PROPERTIES FIXTURES_REQUIRED ehlc_security_pki ENVIRONMENT EHLC_TEST_SECURITY_PKI=${_pki})
  target_compile_definitions(ehlc_dds_tests PRIVATE EHLC_TEST_DDS_DOMAIN=${EHLC_DDS_DOMAIN_LOOPBACK_TEST}
                                                    EHLC_TEST_DDS_DOMAIN_SECURITY=${EHLC_DDS_DOMAIN_SECURITY_TEST})
  # `ehlc topics` on the compiled-in loopback default (no CYCLONEDDS_URI), with a tag of this
  # build tree's: an empty domain of its own.
  string(MD5 _tag "${CMAKE_BINARY_DIR}")
  add_test(NAME cli.Topics COMMAND $<TARGET_FILE:ehlc> topics --domain ${EHLC_DDS_DOMAIN_CLI_TOPICS} --listen-ms 300)
  set_tests_properties(cli.Topics PROPERTIES TIMEOUT 60 ENVIRONMENT "EHLC_DDS_TAG=cli-${_tag}"
                       ENVIRONMENT_MODIFICATION "CYCLONEDDS_URI=unset:"
                       PASS_REGULAR_EXPRESSION "^domain ${EHLC_DDS_DOMAIN_CLI_TOPICS}: 0 other participants, 0 topics")
  # `ehlc echo` the same way: a second of an empty topic as JSON, the end on SIGINT, an unknown topic.
  add_test(NAME cli.Echo COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/io/cli/echo_test.sh $<TARGET_FILE:ehlc>
                                 ${EHLC_DDS_DOMAIN_CLI_ECHO})
  set_tests_properties(cli.Echo PROPERTIES TIMEOUT 60 ENVIRONMENT "EHLC_DDS_TAG=cli-${_tag}"
                       ENVIRONMENT_MODIFICATION "CYCLONEDDS_URI=unset:")
  # `ehlc record` beside the two nodes (tests/io/cli/record_test.sh): stepped, the offline run's
  # files byte for byte, then `results --from` and `plot`; realtime, every 10th tick, no gap.
  foreach(_case stepped realtime)
    string(TOUPPER "${_case}" _upper)
    if(_case STREQUAL "realtime" AND NOT EHLC_SANITIZE STREQUAL "")
      continue()  # release only, as the nodes' other cases below
    endif()
    add_test(NAME cli.Record.${_case} COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/io/cli/record_test.sh ${_case}
                                              $<TARGET_FILE:ehlc> ${EHLC_DDS_DOMAIN_CLI_RECORD_${_upper}} ${PROJECT_SOURCE_DIR})
    set_tests_properties(cli.Record.${_case} PROPERTIES TIMEOUT 60 ENVIRONMENT "EHLC_DDS_TAG=cli-${_tag}"
                         ENVIRONMENT_MODIFICATION "CYCLONEDDS_URI=unset:")
    if(_case STREQUAL "realtime")
      # Its real-time run at normal scheduling, beside a CPU-bound test (the evaluation set's),
      # went 100 ms without a command in a local CI run: alone, as dds.Nodes.loss (4 s).
      set_tests_properties(cli.Record.realtime PROPERTIES RUN_SERIAL TRUE)
    endif()
  endforeach()
  # `ehlc serve` over DDS, stepped (tests/io/cli/serve_test.sh): a simulated hour of segments,
  # setpoints from the topic, a stop, a trip, a reset, the same commands twice; SIGKILL and the
  # resume from its checkpoint. Release only, as the nodes' processes below (CI's time); ASan
  # runs the service's code in process (Service.*) and the nodes' through dds.Nodes.stepped. The
  # hour (two of them, about a minute each here) starts first (COST): the short tests fill the
  # other core meanwhile.
  foreach(_case hour restart)
    if(NOT EHLC_SANITIZE STREQUAL "")
      continue()
    endif()
    string(TOUPPER "${_case}" _upper)
    add_test(NAME cli.Serve.${_case} COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/io/cli/serve_test.sh ${_case}
                                             $<TARGET_FILE:ehlc> ${EHLC_DDS_DOMAIN_CLI_SERVE_${_upper}} ${PROJECT_SOURCE_DIR})
    set_tests_properties(cli.Serve.${_case} PROPERTIES TIMEOUT 180 ENVIRONMENT "EHLC_DDS_TAG=cli-${_tag}"
                         ENVIRONMENT_MODIFICATION "CYCLONEDDS_URI=unset:")
  endforeach()
  if(EHLC_SANITIZE STREQUAL "")
    set_tests_properties(cli.Serve.hour PROPERTIES TIMEOUT 900 COST 1500)
  endif()
  # The nodes as processes (tests/io/nodes/nodes_test.sh): the stepped run in every preset that runs
  # DDS (with `ehlc record` beside it, above); the others in release only, to keep CI within its
  # time (ASan runs the same node code through the stepped run); the real-time runs with states
  # lost alone, as their figures depend on the timing.
  foreach(_case stepped two-axes ddsperf refusals kill enable loss stall exposure)
    string(TOUPPER "${_case}" _upper)
    string(REPLACE "-" "_" _upper "${_upper}")
    if(NOT _case STREQUAL "stepped" AND NOT EHLC_SANITIZE STREQUAL "")
      continue()
    endif()
    add_test(NAME dds.Nodes.${_case}
             COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/io/nodes/nodes_test.sh ${_case} $<TARGET_FILE:ehlc> ${PROJECT_SOURCE_DIR}
                     ${EHLC_DDS_DOMAIN_NODES_${_upper}})
    set_tests_properties(dds.Nodes.${_case} PROPERTIES TIMEOUT 60 ENVIRONMENT "EHLC_DDS_TAG=nodes-${_tag}"
                         ENVIRONMENT_MODIFICATION "CYCLONEDDS_URI=unset:")
  endforeach()
  # The nodes secured (tests/io/nodes/security_nodes_test.sh, docs/security.md): release only, as the
  # nodes' other cases; ASan runs the security code through io/dds/security_test.cpp. Exit 77: no
  # DDS Security plugins in this build.
  # state-intruder: a second participant with the granted plant identity writes states for the
  # axis (ehlc_test_state_intruder, tests/io/nodes/state_intruder.h): security admits it, the binding
  # refuses it (issue 26).
  if(EHLC_SANITIZE STREQUAL "")
    add_executable(ehlc_test_state_intruder io/nodes/state_intruder_main.cpp)
    target_link_libraries(ehlc_test_state_intruder PRIVATE ehlc::io ehlc::build_flags)
    # hosts: the two nodes in network namespaces of their own over a veth pair, the plant in a
    # time namespace two hours ahead (issue 30); skipped (77) where namespaces cannot be made.
    foreach(_case IN ITEMS nodes:NODES state-intruder:STATE_INTRUDER hosts:HOSTS)
      string(REPLACE ":" ";" _pair ${_case})
      list(GET _pair 0 _name)
      list(GET _pair 1 _upper)
      add_test(NAME dds.Security.${_name} COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/io/nodes/security_nodes_test.sh ${_name}
                                                  $<TARGET_FILE:ehlc> ${_pki} ${EHLC_DDS_DOMAIN_SECURITY_${_upper}}
                                                  $<TARGET_FILE:ehlc_test_state_intruder>)
      set_tests_properties(dds.Security.${_name} PROPERTIES TIMEOUT 60 SKIP_RETURN_CODE 77
                           FIXTURES_REQUIRED ehlc_security_pki ENVIRONMENT "EHLC_DDS_TAG=security-${_name}-${_tag}"
                           ENVIRONMENT_MODIFICATION "CYCLONEDDS_URI=unset:")
    endforeach()
    # Three runs of up to 40 s each: ctest's kill would skip the script's cleanup of the namespaces.
    set_tests_properties(dds.Security.hosts PROPERTIES TIMEOUT 150)
  endif()
  if(EHLC_SANITIZE STREQUAL "")
    set_tests_properties(dds.Nodes.loss PROPERTIES RUN_SERIAL TRUE)
    set_tests_properties(dds.Nodes.kill PROPERTIES TIMEOUT 90 COST 500)  # 30 s of the plant's hold, and its start; early
  endif()
  # The fast thread against a plant-node process, under the allocation guard (release only:
  # the sanitizers bring their own allocator), and the setpoint topic followed; each test on a
  # domain of its own, as ctest runs them side by side.
  if(EHLC_SANITIZE STREQUAL "")
    ehlc_test(nodes GUARD TIMED SOURCES io/nodes/fast_thread_test.cpp io/nodes/trust_test.cpp LIBS ehlc::io
              TIMEOUT 60)
    target_compile_definitions(ehlc_nodes_tests PRIVATE EHLC_TEST_DDS_DOMAIN=${EHLC_DDS_DOMAIN_NODES_GUARD}
                                                            EHLC_TEST_DDS_DOMAIN_SETPOINT=${EHLC_DDS_DOMAIN_NODES_SETPOINT}
                                                            EHLC_TEST_DDS_DOMAIN_INTRUDER=${EHLC_DDS_DOMAIN_NODES_INTRUDER}
                                                            EHLC_TEST_DDS_DOMAIN_STATES_STEPPED=${EHLC_DDS_DOMAIN_STATES_STEPPED}
                                                            EHLC_TEST_DDS_DOMAIN_STATES_REALTIME=${EHLC_DDS_DOMAIN_STATES_REALTIME}
                                                            EHLC_TEST_DDS_DOMAIN_STATES_NAN=${EHLC_DDS_DOMAIN_STATES_NAN}
                                                            EHLC_TEST_DDS_DOMAIN_STATES_REBIND=${EHLC_DDS_DOMAIN_STATES_REBIND}
                                                            EHLC_TEST_DDS_DOMAIN_STATES_TWO_PLANTS=${EHLC_DDS_DOMAIN_STATES_TWO_PLANTS}
                                                            EHLC_TEST_DDS_DOMAIN_DRIVE_RUNAWAY=${EHLC_DDS_DOMAIN_DRIVE_RUNAWAY}
                                                            EHLC_TEST_DDS_DOMAIN_DRIVE_COMMANDS=${EHLC_DDS_DOMAIN_DRIVE_COMMANDS}
                                                            EHLC_TEST_DDS_DOMAIN_DRIVE_SEQUENCE=${EHLC_DDS_DOMAIN_DRIVE_SEQUENCE}
                                                            EHLC_TEST_DDS_DOMAIN_DRIVE_SLOW_END=${EHLC_DDS_DOMAIN_DRIVE_SLOW_END}
                                                            EHLC_TEST_DDS_DOMAIN_DRIVE_REST_MOVE=${EHLC_DDS_DOMAIN_DRIVE_REST_MOVE}
                                                            EHLC_TEST_DDS_DOMAIN_STEPPED_AGAIN=${EHLC_DDS_DOMAIN_STEPPED_AGAIN}
                                                            EHLC_BINARY="$<TARGET_FILE:ehlc>")
    add_dependencies(ehlc_nodes_tests ehlc)
  endif()
endif()
ehlc_test(io SOURCES io/base/process_test.cpp io/base/stop_test.cpp io/base/parallel_test.cpp io/base/realtime_report_test.cpp io/experiments/config_test.cpp io/experiments/input_limits_test.cpp io/files/metrics_test.cpp io/files/names_test.cpp io/files/telemetry_test.cpp io/dds/io_pump_test.cpp
          io/nodes/recorder_test.cpp io/rig/simulated_plant_test.cpp io/nodes/axis_session_test.cpp io/tools/doctor_test.cpp
          io/files/checkpoint_test.cpp io/experiments/reference_config_test.cpp io/dds/sequence_check_test.cpp io/files/drive_limits_test.cpp
          io/dds/exposure_test.cpp io/service/service_test.cpp io/service/notify_test.cpp
          LIBS ehlc::io)
# The paper's experiments at full length: release builds only (the sanitizer builds run every
# scenario in its quick version through golden.QuickCommandHashes).
if(EHLC_SANITIZE STREQUAL "")
  ehlc_test(experiment SOURCES io/experiments/experiment_test.cpp LIBS ehlc::io TIMEOUT 600)
endif()

find_program(EHLC_SYSTEMD_ANALYZE systemd-analyze PATHS /usr/bin NO_DEFAULT_PATH REQUIRED)  # cli.SystemdUnits
if(NOT EHLC_THREADED_ONLY)  # files and input: not raced (above)
  add_test(NAME cli.EndToEnd COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/io/cli/cli_test.sh $<TARGET_FILE:ehlc> ${PROJECT_SOURCE_DIR})
  # The shipped systemd units (io/cli/systemd/) through systemd-analyze verify, as docs/deploy.md
  # shows them (tests/io/cli/units_test.sh); systemd-analyze comes with setup.sh's packages.
  add_test(NAME cli.SystemdUnits COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/io/cli/units_test.sh $<TARGET_FILE:ehlc>
                                         ${PROJECT_SOURCE_DIR} ${EHLC_SYSTEMD_ANALYZE})
  # The limits at the command line's edge (tests/io/cli/edge_test.sh, issue 14): each bad input that
  # crashed, hung or was accepted, refused before anything runs; a second or less each.
  foreach(_case deep-keys nan-flags not-regular long-title stroke memory table-path)
    add_test(NAME cli.Edge.${_case}
             COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/io/cli/edge_test.sh ${_case} $<TARGET_FILE:ehlc> ${PROJECT_SOURCE_DIR})
    set_tests_properties(cli.Edge.${_case} PROPERTIES TIMEOUT 60)
  endforeach()
  # Nothing lost (tests/io/cli/outputs_test.sh, issue 14): output directories written whole or not at
  # all, every lost write an error; one test per case, each a few seconds.
  foreach(_case IN ITEMS
          KilledRunLeavesThePreviousCompleteResult:killed-run
          FullDiskExitsNonZeroAndLeavesThePreviousResult:full-disk
          StdoutWriteErrorExitsNonZeroWithAMessage:stdout
          RefusesToReplaceADirectoryThatIsNotAnOutput:not-output
          NoPlotsSummaryListsNoFigure:no-plots)
    string(REPLACE ":" ";" _parts ${_case})
    list(GET _parts 0 _name)
    list(GET _parts 1 _arg)
    add_test(NAME cli.Outputs.${_name} COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/io/cli/outputs_test.sh ${_arg} $<TARGET_FILE:ehlc>)
    set_tests_properties(cli.Outputs.${_name} PROPERTIES TIMEOUT 60)
  endforeach()
endif()
# Checkpoints of a run's learning (tests/io/cli/checkpoint_test.sh, issue 14): a whole file after
# SIGKILL, --resume from it, `ehlc run` with one run; a few seconds each. Not under TSan, to keep
# CI within its time: the saver's threads are race-checked by tests/io/files/checkpoint_test.cpp.
foreach(_case IN ITEMS
        AKilledRunLeavesAWholeCheckpointOfAPublishedSnapshot:killed
        AResumedRunStartsFromTheCheckpointAndLearnsOn:resume
        ScenarioRunsCheckpointAndResumeOneRun:run)
  string(REPLACE ":" ";" _parts ${_case})
  list(GET _parts 0 _name)
  list(GET _parts 1 _arg)
  if(EHLC_THREADED_ONLY)
    break()
  endif()
  add_test(NAME cli.Checkpoint.${_name} COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/io/cli/checkpoint_test.sh ${_arg} $<TARGET_FILE:ehlc>)
  set_tests_properties(cli.Checkpoint.${_name} PROPERTIES TIMEOUT 60)
endforeach()
# `ehlc sweep` (tests/io/cli/sweep_test.sh, issue 15): the CI's 2 x 2 grid, its tables and heat map, a
# grid from a file, bad axes refused. Release only: each point is an `ehlc run` of full length.
if(EHLC_SANITIZE STREQUAL "")
  add_test(NAME cli.Sweep COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/io/cli/sweep_test.sh $<TARGET_FILE:ehlc> ${PROJECT_SOURCE_DIR})
  set_tests_properties(cli.Sweep PROPERTIES TIMEOUT 120)
endif()
# `ehlc doctor` on this machine (tests/io/cli/doctor_test.sh): the table and the JSON agree, and
# with the kernel, swap and RT throttling as the script reads them; exit code 6 on a FAIL.
add_test(NAME cli.Doctor COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/io/cli/doctor_test.sh $<TARGET_FILE:ehlc>)
set_tests_properties(cli.Doctor PROPERTIES TIMEOUT 60)
# SIGINT and SIGTERM during real-time runs (tests/io/cli/signal_test.sh): release only, as a timed
# real-time run; the sanitizers run the same stop through tests/rt/safety_test.cpp.
if(EHLC_SANITIZE STREQUAL "")
  add_test(NAME cli.Signals COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/io/cli/signal_test.sh $<TARGET_FILE:ehlc> ${PROJECT_SOURCE_DIR})
  set_tests_properties(cli.Signals PROPERTIES TIMEOUT 60)
  # `--rt` and `--require-rt` of `ehlc control` and `ehlc plant-node` (tests/io/cli/realtime_test.sh):
  # as root the report before the run; unprivileged (setpriv) exit 7, the refusal named, nothing
  # commanded or served. Release only: under
  # ASan and TSan mlockall locks nothing.
  add_test(NAME cli.Realtime COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/io/cli/realtime_test.sh $<TARGET_FILE:ehlc>
                                     ${EHLC_DDS_DOMAIN_CLI_REALTIME_PLANT})
  set_tests_properties(cli.Realtime PROPERTIES TIMEOUT 60)
  # The threads' report before tick 0 against the kernel's view, unprivileged (the user nobody,
  # no CAP_SYS_NICE): SCHED_FIFO refused, and the report must say so (as root, in the suite).
  add_test(NAME RealTime.TheThreadsSetupIsReportedBeforeTickZeroAsTheKernelSeesIt.Unprivileged
           COMMAND setpriv --reuid=65534 --regid=65534 --clear-groups --inh-caps=-all --bounding-set=-sys_nice,-ipc_lock
                   $<TARGET_FILE:ehlc_rt_tests> --gtest_filter=RealTime.TheThreadsSetupIsReportedBeforeTickZeroAsTheKernelSeesIt)
endif()

add_subdirectory(fuzz)
add_subdirectory(golden)
add_subdirectory(lint)
