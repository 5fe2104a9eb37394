# Python package build (scikit-build-core): the C core as two shared libraries loaded by
# mprc.sim.binding with ctypes, one computing the controllers in double and one in float.
cmake_minimum_required(VERSION 3.17)
project(mprc LANGUAGES C)
set(MPRC_BUILD_TESTS OFF CACHE BOOL "" FORCE)
add_subdirectory(core)
mprc_add_core(mprc_core_f64 OFF SHARED)
mprc_add_core(mprc_core_f32 ON SHARED)
install(TARGETS mprc_core_f64 mprc_core_f32 LIBRARY DESTINATION mprc RUNTIME DESTINATION mprc)
# the core's C sources beside the package, for `mprc export-fmu` (an FMU carries its sources and is
# built from them): mprc/_csrc/include/mprc/*.h and mprc/_csrc/src/*.c, the controllers' and the plant's
install(DIRECTORY core/control/include/ core/sim/include/ DESTINATION mprc/_csrc/include FILES_MATCHING PATTERN "*.h")
install(DIRECTORY core/control/src/ core/sim/src/ DESTINATION mprc/_csrc/src FILES_MATCHING PATTERN "*.c")
