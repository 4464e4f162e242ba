# core/: the algorithms. Allocation-free after init, no exceptions, no RTTI, includes only core/
# and hal/. The stack limit is enforced at compile time; -fstack-usage feeds tools/memory_report.
file(GLOB_RECURSE ONBOARD_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(onboard_core STATIC ${ONBOARD_CORE_SOURCES})
target_link_libraries(onboard_core PUBLIC onboard_hal Eigen3::Eigen)
# Eigen: fixed-size types only; the run-time malloc check is switched on in the allocation test.
target_compile_definitions(onboard_core PUBLIC EIGEN_RUNTIME_NO_MALLOC)
if(NOT ONBOARD_VECTOR_CLONES)
  target_compile_definitions(onboard_core PRIVATE ONBOARD_NO_VECTOR_CLONES)
endif()
set(ONBOARD_CORE_STACK_LIMIT 16384 CACHE STRING "Per-function stack limit (bytes) enforced on core/")
target_compile_options(onboard_core PRIVATE ${ONBOARD_WARNINGS} -fno-exceptions -fno-rtti)
# The optimised builds take core/ at -O3: 2.3 % less time per Intel SLAM update than -O2 in
# alternating rounds, with a byte-identical trajectory and map (no -ffast-math, and ISO C++
# keeps -ffp-contract=off, so the floating-point results do not change; docs/benchmarks/slam.md).
# The rest of the tree stays at the build type's -O2: GCC 12's -O3 raises a false -Wrestrict in
# std::string code there, and none of it is on the SLAM path.
target_compile_options(onboard_core PRIVATE $<$<CONFIG:RelWithDebInfo,Release>:-O3>)
# Stack accounting is GCC's (-fcallgraph-info feeds tools/memory_report.py); clang builds the
# fuzzers and the same code without it.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  target_compile_options(onboard_core PRIVATE -fstack-usage -fcallgraph-info=su
      -Wstack-usage=${ONBOARD_CORE_STACK_LIMIT})
endif()
