cmake_minimum_required(VERSION 3.25)
project(jamdem VERSION 0.1.0 LANGUAGES C CXX)  # C: FindHDF5 probes with a C compiler

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(JAMDEM_NATIVE "Compile for this machine's vector instructions (-march=native)" ON)
option(JAMDEM_BUILD_TESTS "Build the GoogleTest suite" ON)
option(JAMDEM_BUILD_BENCH "Build the Google Benchmark kernels" ON)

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
# -march goes on the engine's own targets (jamdem_build below), so that the
# portable twin can be built from the same sources beside the native build.
option(JAMDEM_PORTABLE_TWIN "With JAMDEM_NATIVE, also build jamdem-portable, for clusters" ON)
# The twin's instruction set: AVX2 and FMA (Intel Haswell, AMD Zen and every
# x86 cluster node since), which keeps the kernels vectorised; x86-64 runs on
# anything, at a fifth of the speed.
set(JAMDEM_PORTABLE_ARCH "x86-64-v3" CACHE STRING "-march of jamdem-portable")

# The engine's revision goes into every output file's attributes.
execute_process(COMMAND git describe --always --dirty --abbrev=12
                WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}
                OUTPUT_VARIABLE JAMDEM_REVISION OUTPUT_STRIP_TRAILING_WHITESPACE
                ERROR_QUIET)
if(NOT JAMDEM_REVISION)
  set(JAMDEM_REVISION "unknown")
endif()
configure_file(src/revision.hpp.in ${CMAKE_BINARY_DIR}/generated/revision.hpp @ONLY)

set(JAMDEM_KERNEL_SOURCES
  kernels/cells.cpp
  kernels/neighbours.cpp
  kernels/contact_forces.cpp
  kernels/integrate.cpp
  kernels/packed_particles.cpp)
set(JAMDEM_CORE_SOURCES
  src/material.cpp
  src/profile.cpp
  src/prepare.cpp
  src/engine.cpp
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

# The kernels, the core and the binary for one instruction set `arch` (a
# -march value, or "x86-64", the compiler's default); `suffix` names the
# targets ("" for the default build, "-portable" for the twin).
function(jamdem_build suffix arch)
  add_library(jamdem_kernels${suffix} STATIC ${JAMDEM_KERNEL_SOURCES})
  target_include_directories(jamdem_kernels${suffix} PUBLIC ${CMAKE_SOURCE_DIR})
  target_link_libraries(jamdem_kernels${suffix} PUBLIC OpenMP::OpenMP_CXX)
  if(NOT arch STREQUAL "x86-64")
    target_compile_options(jamdem_kernels${suffix} PUBLIC -march=${arch})
  endif()
  target_compile_definitions(jamdem_kernels${suffix} PUBLIC JAMDEM_ARCH="${arch}")

  add_library(jamdem_core${suffix} STATIC ${JAMDEM_CORE_SOURCES})
  target_include_directories(jamdem_core${suffix} PUBLIC ${CMAKE_SOURCE_DIR} ${CMAKE_BINARY_DIR}/generated
                                                         ${HDF5_INCLUDE_DIRS})
  target_link_libraries(jamdem_core${suffix} PUBLIC jamdem_kernels${suffix} Eigen3::Eigen tomlplusplus::tomlplusplus
                                                    ${HDF5_C_LIBRARIES})

  add_executable(jamdem${suffix} src/main.cpp src/campaign_cli.cpp src/cpu_needs.cpp src/cpu_check.cpp)
  target_link_libraries(jamdem${suffix} PRIVATE jamdem_core${suffix} CLI11::CLI11)
  target_compile_definitions(jamdem${suffix} PRIVATE JAMDEM_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
endfunction()

if(JAMDEM_NATIVE)
  jamdem_build("" "native")
  if(JAMDEM_PORTABLE_TWIN)
    jamdem_build("-portable" "${JAMDEM_PORTABLE_ARCH}")
  endif()
else()
  jamdem_build("" "x86-64")
endif()

if(JAMDEM_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(JAMDEM_BUILD_BENCH)
  add_subdirectory(bench)
endif()

# The CPU check must run on any x86-64 CPU: it comes last on the command line,
# so this -march wins over the target's.
set_source_files_properties(src/cpu_check.cpp PROPERTIES COMPILE_OPTIONS -march=x86-64)
# GCC 12's own AVX-512 header warns (falsely) through Eigen's vectorised code.
set_source_files_properties(src/observables.cpp src/analysis.cpp PROPERTIES COMPILE_OPTIONS -Wno-maybe-uninitialized)
