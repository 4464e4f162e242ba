cmake_minimum_required(VERSION 3.22)
project(onboard VERSION 0.1.0 LANGUAGES CXX)

# One build for the onboard controller. Options:
#   ONBOARD_SANITIZE  build everything with AddressSanitizer + UndefinedBehaviorSanitizer
#   ONBOARD_FUZZ      build the libFuzzer targets in tests/fuzz (needs CMAKE_CXX_COMPILER=clang++)
#   ONBOARD_TESTS     build the Catch2 tests (default ON)
#   ONBOARD_VECTOR_CLONES  x86-64: the scan matcher's lanes also for AVX2, picked at load time
#                     (default ON; OFF builds the baseline alone, for tools/check_isa_determinism.sh)
option(ONBOARD_SANITIZE "Build with ASan + UBSan" OFF)
option(ONBOARD_FUZZ "Build libFuzzer targets (clang)" OFF)
option(ONBOARD_TESTS "Build the Catch2 test suite" ON)
option(ONBOARD_VECTOR_CLONES "Compile the scan matcher's vector lanes for AVX2 as well as the baseline (x86-64, GCC)" ON)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

# Warnings are errors for the project's own code (applied per target, not to third-party headers).
set(ONBOARD_WARNINGS -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion
    -Wnon-virtual-dtor -Wold-style-cast -Wcast-align -Wnull-dereference -Werror)

if(ONBOARD_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
  add_compile_definitions(ONBOARD_SANITIZED=1)
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(ZLIB REQUIRED)

include_directories(${PROJECT_SOURCE_DIR})

add_subdirectory(hal)
add_subdirectory(core)
add_subdirectory(sim_hal)
add_subdirectory(drivers)
add_subdirectory(firmware)
add_subdirectory(tools)

if(ONBOARD_TESTS OR ONBOARD_FUZZ)
  enable_testing()
  add_subdirectory(tests)
endif()
