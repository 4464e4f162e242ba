if(ONBOARD_TESTS)
  find_package(Catch2 2.13 REQUIRED)
  include(Catch)
  file(GLOB_RECURSE ONBOARD_TEST_SOURCES CONFIGURE_DEPENDS
       ${CMAKE_CURRENT_SOURCE_DIR}/core/*.cpp
       ${CMAKE_CURRENT_SOURCE_DIR}/sim_hal/*.cpp
       ${CMAKE_CURRENT_SOURCE_DIR}/firmware/*.cpp
       ${CMAKE_CURRENT_SOURCE_DIR}/tools/*.cpp
       ${CMAKE_CURRENT_SOURCE_DIR}/drivers/*.cpp)
  add_executable(onboard_tests main.cpp ${ONBOARD_TEST_SOURCES})
  target_link_libraries(onboard_tests PRIVATE onboard_firmware_lib onboard_eval onboard_drivers onboard_sim_hal onboard_core
      onboard_alloc_counter Catch2::Catch2)
  target_compile_options(onboard_tests PRIVATE ${ONBOARD_WARNINGS})
  target_compile_definitions(onboard_tests PRIVATE
      ONBOARD_BINARY="$<TARGET_FILE:onboard>"
      ONBOARD_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
      ONBOARD_SHARED_DATA="${PROJECT_SOURCE_DIR}/../shared/data")
  add_dependencies(onboard_tests onboard)
  # --warn NoTests: a test whose name ctest mangled fails instead of passing with nothing run.
  catch_discover_tests(onboard_tests EXTRA_ARGS --warn NoTests PROPERTIES TIMEOUT 600)
  # ctest splits a test name at ';', and Catch then runs no test and passes: seventeen tests
  # never ran under ctest that way. An unpaired '[' makes CMake's list keep the ';' after it, and
  # catch_discover_tests then joined that name with every later one into one test. No name may
  # hold a ';' or an unpaired bracket.
  add_test(NAME test_names_hold_no_semicolon_or_unpaired_bracket
           COMMAND bash -c "$<TARGET_FILE:onboard_tests> --list-test-names-only | awk '{ o = gsub(/\\[/, \"[\"); c = gsub(/\\]/, \"]\"); if (o != c || index($0, \";\")) { print NR \": \" $0; bad = 1 } } END { exit bad }'")
  # The static-memory profile end to end: stack analysis needs GCC's -fcallgraph-info.
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    add_test(NAME memory_report COMMAND bash ${PROJECT_SOURCE_DIR}/tools/memory_report_test.sh
             ${PROJECT_BINARY_DIR} $<TARGET_FILE:onboard>)
    set_tests_properties(memory_report PROPERTIES TIMEOUT 300)
  endif()
  # Hardware-in-the-loop (tools/hil_run.py): the device emulators fed by one simulated world +
  # the real binary with the real drivers, in real time (about 2 minutes of wall time in total).
  find_package(Python3 COMPONENTS Interpreter)
  if(Python3_Interpreter_FOUND)
    set(ONBOARD_HIL ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/tools/hil_run.py --build ${PROJECT_BINARY_DIR} --check)
    # --max-collisions 1: before the tour's scan check (eighth session) the simulator alone
    # (onboard --world office --mode slam --particles 10 --laser hokuyo --odometry-noise none
    # --duration 60) touched a wall once on this tour; now the check stops it in front of the wall
    # (0 collisions, 93 check stops in one run). The bound is kept for the real-time run's jitter.
    add_test(NAME hil_scip_slam_60s COMMAND ${ONBOARD_HIL} --laser scip --mode slam --particles 10 --duration 60
             --max-collisions 1 --out ${PROJECT_BINARY_DIR}/hil/scip_slam)
    add_test(NAME hil_sick_slam_20s COMMAND ${ONBOARD_HIL} --laser sick --mode slam --particles 10 --duration 20
             --out ${PROJECT_BINARY_DIR}/hil/sick_slam)
    # The emulator measures the fault -> zero command latency in wall time: 30 ms (one 10 ms cycle
    # plus slack) holds the release build to it; under ASan + UBSan every cycle runs 2-3x slower
    # and a busy machine pushed it to 30.4 ms once (the controller-side check, a zero command in
    # the same cycle, is unchanged), so the sanitized run only bounds it loosely.
    set(HIL_LATENCY_BOUND)
    if(ONBOARD_SANITIZE)
      set(HIL_LATENCY_BOUND --max-zero-ms 60)
    endif()
    add_test(NAME hil_faults_stall_estop COMMAND ${ONBOARD_HIL} --laser scip --mode map --duration 24
             --stall-laser 8:2 --estop-at 16:2 ${HIL_LATENCY_BOUND} --out ${PROJECT_BINARY_DIR}/hil/faults)
    set_tests_properties(hil_scip_slam_60s hil_sick_slam_20s hil_faults_stall_estop PROPERTIES
        TIMEOUT 180 LABELS hil RUN_SERIAL FALSE)
    # The step-bias diagnostic (tools/motion_bias.py) on a crafted pair with a known bias.
    add_test(NAME motion_bias_self_test COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/tools/motion_bias.py --self-test)
    # The alternating-rounds timing tool's parsing and per-round ratios (tools/bench_speed.py).
    add_test(NAME bench_speed_self_test COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/tools/bench_speed.py --self-test)
  endif()
endif()

if(ONBOARD_FUZZ)
  add_subdirectory(fuzz)
endif()
