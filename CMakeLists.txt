cmake_minimum_required(VERSION 3.25)
project(jamdem VERSION 0.1.0 LANGUAGES C CXX)  # C: FindHDF5 probes with a C compiler

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(JAMDEM_NATIVE "Build for this machine's CPU only (-march=native everywhere), without run-time dispatch" OFF)
# A build tree configured before run-time dispatch holds JAMDEM_NATIVE=ON,
# the old default, and the portable twin's options: reset them once, or
# such a tree (build/ of every checkout) would go on building for its CPU only.
if(DEFINED CACHE{JAMDEM_PORTABLE_TWIN})
  message(STATUS "jamdem: a build tree from before run-time dispatch: JAMDEM_NATIVE reset to OFF")
  set(JAMDEM_NATIVE OFF CACHE BOOL "Build for this machine's CPU only (-march=native everywhere), without run-time dispatch" FORCE)
  unset(JAMDEM_PORTABLE_TWIN CACHE)
  unset(JAMDEM_PORTABLE_ARCH CACHE)
endif()
option(JAMDEM_BUILD_TESTS "Build the GoogleTest suite" ON)
option(JAMDEM_BUILD_BENCH "Build the Google Benchmark kernels" ON)
option(JAMDEM_FUZZ "Build the libFuzzer targets of tests/fuzz/, everything under ASan and UBSan (clang only)" OFF)

find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(tomlplusplus REQUIRED)
find_package(CLI11 REQUIRED)

# -fno-math-errno lets GCC inline sqrt; nothing here reads errno.
# -fno-trapping-math: nothing here traps on floating-point exceptions, and
# without it GCC will not vectorise the portable force loop (it would not
# if-convert the pair law's select); it changes no value.
# -ffp-contract=off: a vector loop and its scalar remainder must round alike. No -ffast-math: it would let the compiler reorder
# sums, and results must not depend on how the compiler felt that day.
add_compile_options(-Wall -Wextra -fno-math-errno -fno-trapping-math -ffp-contract=off)
# The fuzzer build: coverage feedback in every object, so that libFuzzer sees
# into the parsers' callees; the targets link libFuzzer itself (tests/fuzz/).
if(JAMDEM_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "JAMDEM_FUZZ needs clang's libFuzzer: configure with -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ in a build tree of its own")
  endif()
  # -fno-sanitize=alignment: clang 14 crashes emitting that check for the
  # kernels' `omp simd aligned` (the GCC sanitizer leg of .ci/run checks it).
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize=alignment
                      -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
# The default build is one binary for every x86-64 CPU: the engine is
# compiled for baseline x86-64, and its hot kernels once per ISA path
# (jamdem_isa_kernels below), chosen at run time (kernels/dispatch.hpp).
# JAMDEM_NATIVE builds it all for this machine's CPU, with one path.
if(JAMDEM_NATIVE)
  add_compile_options(-march=native)
  add_compile_definitions(JAMDEM_ARCH="native" JAMDEM_NATIVE_BUILD)
else()
  add_compile_definitions(JAMDEM_ARCH="x86-64")
endif()

# The engine's revision goes into every output file's attributes: taken at
# every build (src/revision.cmake), so a build after a commit records it.
set(JAMDEM_REVISION_HEADER ${CMAKE_BINARY_DIR}/generated/revision.hpp)
add_custom_target(jamdem_revision
                  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${CMAKE_SOURCE_DIR} -DOUTPUT=${JAMDEM_REVISION_HEADER}
                          -P ${CMAKE_SOURCE_DIR}/src/revision.cmake
                  BYPRODUCTS ${JAMDEM_REVISION_HEADER}
                  COMMENT "jamdem revision")

# The kernels compiled once per ISA path; the rest of kernels/ once.
set(JAMDEM_ISA_SOURCES
  kernels/contact_forces.cpp
  kernels/integrate.cpp
  kernels/neighbour_range.cpp
  kernels/kernel_table.cpp)
set(JAMDEM_KERNEL_SOURCES
  kernels/cells.cpp
  kernels/decomposition.cpp
  kernels/neighbours.cpp
  kernels/near_rows.cpp
  kernels/packed_particles.cpp
  kernels/contact_measurements.cpp
  kernels/fire.cpp
  kernels/dispatch.cpp)
set(JAMDEM_CORE_SOURCES
  src/material.cpp
  src/legs.cpp
  src/profile.cpp
  src/prepare.cpp
  src/engine.cpp
  src/minimiser.cpp
  src/quasistatic.cpp
  src/contact_set.cpp
  src/observables.cpp
  src/rattlers.cpp
  src/h5.cpp
  src/series_writer.cpp
  src/run_directory.cpp
  src/checkpoint.cpp
  src/signals.cpp
  src/status.cpp
  src/run.cpp
  src/phase_plan.cpp
  src/driver.cpp
  src/bench.cpp
  src/events.cpp
  src/frame.cpp
  src/durable.cpp
  src/snapshots.cpp
  src/analysis.cpp
  src/leg_analysis.cpp
  src/thread_tuner.cpp
  src/plan.cpp
  src/campaign_dir.cpp
  src/campaign_task.cpp
  src/campaign_status.cpp
  src/campaign_pool.cpp
  src/campaign_slurm.cpp
  src/ensemble.cpp
  src/branch.cpp
  src/lammps_data.cpp)

add_library(jamdem_kernels STATIC ${JAMDEM_KERNEL_SOURCES})
target_include_directories(jamdem_kernels PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(jamdem_kernels PUBLIC OpenMP::OpenMP_CXX)

# One ISA path's kernels, compiled with the given options into the namespace
# jamdem::isa_NAME (kernels/isa_kernels.hpp), and linked into jamdem_kernels.
function(jamdem_isa_kernels name)
  add_library(jamdem_isa_${name} OBJECT ${JAMDEM_ISA_SOURCES})
  target_include_directories(jamdem_isa_${name} PRIVATE ${CMAKE_SOURCE_DIR})
  target_link_libraries(jamdem_isa_${name} PRIVATE OpenMP::OpenMP_CXX)
  target_compile_options(jamdem_isa_${name} PRIVATE ${ARGN})
  target_compile_definitions(jamdem_isa_${name} PRIVATE JAMDEM_ISA_NS=isa_${name})
  target_sources(jamdem_kernels PRIVATE $<TARGET_OBJECTS:jamdem_isa_${name}>)
  set_property(GLOBAL APPEND PROPERTY JAMDEM_ISA_PATHS ${name})  # for tests/CMakeLists.txt
endfunction()

if(JAMDEM_NATIVE)
  jamdem_isa_kernels(native)  # -march=native, as everything
else()
  # Generic tuning. GCC 12 already takes 512-bit vectors for x86-64-v4
  # (-mprefer-vector-width=512 changed no instruction of these objects),
  # and the force kernel is explicit AVX-512 either way.
  jamdem_isa_kernels(avx512 -march=x86-64-v4)
  jamdem_isa_kernels(avx2 -march=x86-64-v3)
  jamdem_isa_kernels(x86_64)
endif()

add_library(jamdem_core STATIC ${JAMDEM_CORE_SOURCES})
add_dependencies(jamdem_core jamdem_revision)
target_include_directories(jamdem_core PUBLIC ${CMAKE_SOURCE_DIR} ${CMAKE_BINARY_DIR}/generated ${HDF5_INCLUDE_DIRS})
target_link_libraries(jamdem_core PUBLIC jamdem_kernels Eigen3::Eigen tomlplusplus::tomlplusplus ${HDF5_C_LIBRARIES})

add_executable(jamdem src/main.cpp src/campaign_cli.cpp src/cpu_needs.cpp src/cpu_check.cpp)
target_link_libraries(jamdem PRIVATE jamdem_core CLI11::CLI11)
target_compile_definitions(jamdem PRIVATE JAMDEM_SOURCE_DIR="${CMAKE_SOURCE_DIR}")

if(JAMDEM_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(JAMDEM_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(JAMDEM_FUZZ)
  add_subdirectory(tests/fuzz)
endif()

# The CPU check must run on any x86-64 CPU: it comes last on the command line,
# so this -march wins over JAMDEM_NATIVE's.
set_source_files_properties(src/cpu_check.cpp PROPERTIES COMPILE_OPTIONS -march=x86-64)
# GCC 12's own AVX-512 header warns (falsely) through Eigen's vectorised code.
set_source_files_properties(src/observables.cpp src/analysis.cpp PROPERTIES COMPILE_OPTIONS -Wno-maybe-uninitialized)
