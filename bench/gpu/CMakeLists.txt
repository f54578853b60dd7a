# GPU benchmarks (docs/PERFORMANCE.md, "GPU"): Figure 4 sweep, sort methods, filtered flatten,
# file to file.
add_executable(fpc_gpu_bench fpc_gpu_bench.cpp sort_bench.cu)
target_include_directories(fpc_gpu_bench PRIVATE ${PROJECT_SOURCE_DIR}/core/src)
target_link_libraries(fpc_gpu_bench PRIVATE fpc::core TBB::tbb CUDA::cudart)
fpc_set_warnings(fpc_gpu_bench)
