# Python package build (scikit-build-core): the C core as two shared libraries loaded by
# mprc._core with ctypes, one computing the controllers in double and one in float.
cmake_minimum_required(VERSION 3.17)
project(mprc LANGUAGES C)
set(MPRC_BUILD_TESTS OFF CACHE BOOL "" FORCE)
add_subdirectory(core)
mprc_add_core(mprc_core_f64 OFF SHARED)
mprc_add_core(mprc_core_f32 ON SHARED)
install(TARGETS mprc_core_f64 mprc_core_f32 LIBRARY DESTINATION mprc RUNTIME DESTINATION mprc)
