# The portable C99 core of mprc: control/ the controllers (embeddable, deployed) and sim/ the plant,
# the simulation kernel and the binding tables (host only).
# Builds on its own:  cmake -S core -B build/core && cmake --build build/core && ctest --test-dir build/core
cmake_minimum_required(VERSION 3.17)
project(mprc_core VERSION 0.1.0 LANGUAGES C)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release)
endif()
set(CMAKE_C_STANDARD 99)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
if(NOT DEFINED CMAKE_POSITION_INDEPENDENT_CODE)
  set(CMAKE_POSITION_INDEPENDENT_CODE ON)
endif()

option(MPRC_USE_FLOAT "controllers compute in float (mprc_real = float)" OFF)
option(MPRC_BUILD_TESTS "build the C unit tests" ON)

# No fused multiply-add contraction: results must not depend on the target's FMA unit,
# so the C matches the Python twin bit for bit in double.
set(MPRC_C_FLAGS -Wall -Wextra -ffp-contract=off CACHE INTERNAL "")

set(MPRC_CORE_DIR ${CMAKE_CURRENT_LIST_DIR} CACHE INTERNAL "the core source folder")
set(MPRC_CONTROL_DIR ${MPRC_CORE_DIR}/control CACHE INTERNAL "the controllers (embeddable)")
set(MPRC_SIM_DIR ${MPRC_CORE_DIR}/sim CACHE INTERNAL "the plant, the kernel and the binding tables (host only)")
set(MPRC_CONTROL_SOURCES ${MPRC_CONTROL_DIR}/src/pi.c ${MPRC_CONTROL_DIR}/src/eso.c ${MPRC_CONTROL_DIR}/src/rc.c
    ${MPRC_CONTROL_DIR}/src/resonator.c ${MPRC_CONTROL_DIR}/src/servo.c ${MPRC_CONTROL_DIR}/src/trig.c
    ${MPRC_CONTROL_DIR}/src/excitation.c
    CACHE INTERNAL "controller sources (embeddable)")
set(MPRC_SIM_SOURCES ${MPRC_SIM_DIR}/src/plant.c ${MPRC_SIM_DIR}/src/sim.c CACHE INTERNAL "plant and kernel sources")
# the struct layout and constant tables a binding checks itself against (mprc/layout.h): host only
set(MPRC_HOST_SOURCES ${MPRC_SIM_DIR}/src/layout.c CACHE INTERNAL "binding tables (host libraries only)")
# layout.c checks its rows' types against the headers by generic selections (_Generic): C11, that file alone,
# for the targets of the directory this is called in
function(mprc_layout_c11)
  set_source_files_properties(${MPRC_SIM_DIR}/src/layout.c PROPERTIES COMPILE_OPTIONS
                              "$<$<C_COMPILER_ID:GNU,Clang,AppleClang>:-std=c11>;$<$<C_COMPILER_ID:MSVC>:/std:c11>")
endfunction()

# mprc_add_core(<name> <float: ON/OFF>): the control + simulation library (and the binding tables) for one scalar type
function(mprc_add_core name use_float type)
  mprc_layout_c11()
  add_library(${name} ${type} ${MPRC_CONTROL_SOURCES} ${MPRC_SIM_SOURCES} ${MPRC_HOST_SOURCES})
  target_include_directories(${name} PUBLIC ${MPRC_CONTROL_DIR}/include ${MPRC_SIM_DIR}/include)
  target_compile_options(${name} PRIVATE ${MPRC_C_FLAGS})
  if(use_float)
    target_compile_definitions(${name} PUBLIC MPRC_USE_FLOAT)
  endif()
  find_library(MATH_LIBRARY m)
  if(MATH_LIBRARY)
    target_link_libraries(${name} PUBLIC ${MATH_LIBRARY})
  endif()
endfunction()

# ---- mprc_control: the embeddable controller on its own (pi, resonator, servo) -----------------
# C99, no allocation, no recursion, only <stdint.h> <stddef.h> <stdbool.h> <math.h>; clean under
# strict warnings with gcc and clang, in float (-DMPRC_USE_FLOAT=ON) and double. Built, tested and
# installed (headers, static library, CMake package `mprc` with target mprc::control, pkg-config
# `mprc`) when core/ is the top-level project, e.g. for a cross toolchain:
#   cmake -S core -B build -DCMAKE_TOOLCHAIN_FILE=arm.cmake -DMPRC_USE_FLOAT=ON -DMPRC_BUILD_TESTS=OFF
#   cmake --build build && cmake --install build --prefix /opt/mprc
if(CMAKE_CURRENT_SOURCE_DIR STREQUAL CMAKE_SOURCE_DIR)
  set(MPRC_TOP_LEVEL ON)
else()
  set(MPRC_TOP_LEVEL OFF)
endif()
option(MPRC_EMBEDDED "build and install the embeddable controller library mprc_control" ${MPRC_TOP_LEVEL})
option(MPRC_WERROR "warnings are errors in mprc_control" ON)

if(MPRC_EMBEDDED)
  include(GNUInstallDirs)
  include(CMakePackageConfigHelpers)
  set(MPRC_STRICT_FLAGS)
  if(CMAKE_C_COMPILER_ID MATCHES "GNU|Clang")
    set(MPRC_STRICT_FLAGS -Wall -Wextra -Wconversion -Wshadow -Wpedantic -Wdouble-promotion
        -Wstrict-prototypes -Wmissing-prototypes -Wvla -ffp-contract=off)
    if(MPRC_WERROR)
      list(APPEND MPRC_STRICT_FLAGS -Werror)
    endif()
  endif()
  set(MPRC_CONTROL_HEADERS)
  foreach(h real enums pi eso rc ff resonator servo trig excitation)
    list(APPEND MPRC_CONTROL_HEADERS ${MPRC_CONTROL_DIR}/include/mprc/${h}.h)
  endforeach()
  add_library(mprc_control STATIC ${MPRC_CONTROL_SOURCES})
  add_library(mprc::control ALIAS mprc_control)
  set_target_properties(mprc_control PROPERTIES EXPORT_NAME control C_STANDARD 99 C_STANDARD_REQUIRED ON
                        C_EXTENSIONS OFF PUBLIC_HEADER "${MPRC_CONTROL_HEADERS}")
  target_include_directories(mprc_control PUBLIC $<BUILD_INTERFACE:${MPRC_CONTROL_DIR}/include>
                             $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_compile_options(mprc_control PRIVATE ${MPRC_STRICT_FLAGS})
  set(MPRC_PC_CFLAGS "")
  set(MPRC_REAL double)
  if(MPRC_USE_FLOAT)
    target_compile_definitions(mprc_control PUBLIC MPRC_USE_FLOAT)
    set(MPRC_PC_CFLAGS "-DMPRC_USE_FLOAT")
    set(MPRC_REAL float)
  endif()
  find_library(MPRC_LIBM m)
  set(MPRC_PC_LIBM "")
  if(MPRC_LIBM)
    target_link_libraries(mprc_control PUBLIC m)  # by name, so the installed package stays relocatable
    set(MPRC_PC_LIBM "-lm")
  endif()

  install(TARGETS mprc_control EXPORT mprc-targets
          ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
          PUBLIC_HEADER DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/mprc)
  install(EXPORT mprc-targets NAMESPACE mprc:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/mprc)
  configure_package_config_file(${MPRC_CORE_DIR}/cmake/mprc-config.cmake.in
                                ${CMAKE_CURRENT_BINARY_DIR}/mprc-config.cmake
                                INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/mprc)
  write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/mprc-config-version.cmake
                                   VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
  install(FILES ${CMAKE_CURRENT_BINARY_DIR}/mprc-config.cmake ${CMAKE_CURRENT_BINARY_DIR}/mprc-config-version.cmake
          DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/mprc)
  # relocatable: the prefix is found from the .pc file's own folder (cmake --install --prefix works)
  file(RELATIVE_PATH MPRC_PC_UP "/mprc/${CMAKE_INSTALL_LIBDIR}/pkgconfig" "/mprc")
  string(REGEX REPLACE "/$" "" MPRC_PC_UP "${MPRC_PC_UP}")
  set(MPRC_PC_PREFIX "\${pcfiledir}/${MPRC_PC_UP}")
  if(IS_ABSOLUTE "${CMAKE_INSTALL_LIBDIR}")
    set(MPRC_PC_PREFIX "${CMAKE_INSTALL_PREFIX}")
    set(MPRC_PC_LIBDIR "${CMAKE_INSTALL_LIBDIR}")
  else()
    set(MPRC_PC_LIBDIR "\${prefix}/${CMAKE_INSTALL_LIBDIR}")
  endif()
  if(IS_ABSOLUTE "${CMAKE_INSTALL_INCLUDEDIR}")
    set(MPRC_PC_INCLUDEDIR "${CMAKE_INSTALL_INCLUDEDIR}")
  else()
    set(MPRC_PC_INCLUDEDIR "\${prefix}/${CMAKE_INSTALL_INCLUDEDIR}")
  endif()
  configure_file(${MPRC_CORE_DIR}/cmake/mprc.pc.in ${CMAKE_CURRENT_BINARY_DIR}/mprc.pc @ONLY)
  install(FILES ${CMAKE_CURRENT_BINARY_DIR}/mprc.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)
endif()

# ---- mprc_core: the host library (controllers, plant, kernel, binding tables) and the C unit tests ----
if(MPRC_EMBEDDED)
  # the plant, the kernel and the tables over mprc_control: the controllers compiled once, not twice
  mprc_layout_c11()
  add_library(mprc_core STATIC ${MPRC_SIM_SOURCES} ${MPRC_HOST_SOURCES})
  target_include_directories(mprc_core PUBLIC ${MPRC_SIM_DIR}/include)
  target_compile_options(mprc_core PRIVATE ${MPRC_C_FLAGS})
  target_link_libraries(mprc_core PUBLIC mprc_control)
else()
  mprc_add_core(mprc_core ${MPRC_USE_FLOAT} STATIC)
endif()

if(MPRC_BUILD_TESTS AND MPRC_TOP_LEVEL)
  enable_testing()
  add_executable(test_core tests/test_core.c)
  target_link_libraries(test_core PRIVATE mprc_core)
  target_compile_options(test_core PRIVATE ${MPRC_C_FLAGS})
  add_test(NAME test_core COMMAND test_core)
endif()

# ---- the libFuzzer harness over the controller API (clang): core/fuzz/README.md ----------------
option(MPRC_FUZZ "build core/fuzz/fuzz_servo.c with libFuzzer, ASan and UBSan (needs clang)" OFF)
if(MPRC_FUZZ)
  set(MPRC_FUZZ_FLAGS -g -O1 -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all)
  add_executable(fuzz_servo ${MPRC_CORE_DIR}/fuzz/fuzz_servo.c ${MPRC_CONTROL_SOURCES})
  target_include_directories(fuzz_servo PRIVATE ${MPRC_CONTROL_DIR}/include)
  target_compile_options(fuzz_servo PRIVATE ${MPRC_FUZZ_FLAGS} -ffp-contract=off)
  target_link_options(fuzz_servo PRIVATE ${MPRC_FUZZ_FLAGS})
  if(MPRC_USE_FLOAT)
    target_compile_definitions(fuzz_servo PRIVATE MPRC_USE_FLOAT)
  endif()
  target_link_libraries(fuzz_servo PRIVATE m)
endif()
