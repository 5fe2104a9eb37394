# The portable C99 core of mprc: controllers (embeddable) and the plant/simulation kernel.
# Builds on its own:  cmake -S core -B build/core && cmake --build build/core && ctest --test-dir build/core
cmake_minimum_required(VERSION 3.17)
project(mprc_core VERSION 0.1.0 LANGUAGES C)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release)
endif()
set(CMAKE_C_STANDARD 99)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

option(MPRC_USE_FLOAT "controllers compute in float (mprc_real = float)" OFF)
option(MPRC_BUILD_TESTS "build the C unit tests" ON)

# No fused multiply-add contraction: results must not depend on the target's FMA unit,
# so the C matches the Python twin bit for bit in double.
set(MPRC_C_FLAGS -Wall -Wextra -ffp-contract=off CACHE INTERNAL "")

set(MPRC_CORE_DIR ${CMAKE_CURRENT_LIST_DIR} CACHE INTERNAL "the core source folder")
set(MPRC_CONTROL_SOURCES ${MPRC_CORE_DIR}/src/pi.c ${MPRC_CORE_DIR}/src/resonator.c ${MPRC_CORE_DIR}/src/servo.c
    CACHE INTERNAL "controller sources (embeddable)")
set(MPRC_SIM_SOURCES ${MPRC_CORE_DIR}/src/plant.c ${MPRC_CORE_DIR}/src/sim.c CACHE INTERNAL "plant and kernel sources")

# mprc_add_core(<name> <float: ON/OFF>): the control + simulation library for one scalar type
function(mprc_add_core name use_float type)
  add_library(${name} ${type} ${MPRC_CONTROL_SOURCES} ${MPRC_SIM_SOURCES})
  target_include_directories(${name} PUBLIC ${MPRC_CORE_DIR}/include)
  target_compile_options(${name} PRIVATE ${MPRC_C_FLAGS})
  if(use_float)
    target_compile_definitions(${name} PUBLIC MPRC_USE_FLOAT)
  endif()
  find_library(MATH_LIBRARY m)
  if(MATH_LIBRARY)
    target_link_libraries(${name} PUBLIC ${MATH_LIBRARY})
  endif()
endfunction()

mprc_add_core(mprc_core ${MPRC_USE_FLOAT} STATIC)

if(MPRC_BUILD_TESTS AND CMAKE_CURRENT_SOURCE_DIR STREQUAL CMAKE_SOURCE_DIR)
  enable_testing()
  add_executable(test_core tests/test_core.c)
  target_link_libraries(test_core PRIVATE mprc_core)
  target_compile_options(test_core PRIVATE ${MPRC_C_FLAGS})
  add_test(NAME test_core COMMAND test_core)
endif()
