find_package(benchmark REQUIRED)

# Google Benchmark of the kernels on jammed states (bench/README.md).
add_executable(jamdem_kernel_bench kernels.cpp)
target_link_libraries(jamdem_kernel_bench PRIVATE jamdem_core benchmark::benchmark)
target_compile_definitions(jamdem_kernel_bench PRIVATE JAMDEM_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
