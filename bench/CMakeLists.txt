# Benchmarks. bench/flatten_vs_oiiotool.sh is a script (fpctool against oiiotool); the GPU
# benchmarks (Figure 4, sort methods, file to file) are programs in gpu/; Table 1 and Figure 2
# of the paper are fpc_table1 and figure2.sh; fpc_bench_filtered times flatten_filtered against
# the plain flatten on the CPU and, with a device, on the GPU.
if(FPC_HAVE_CUDA)
  add_subdirectory(gpu)
endif()

# The paper's Table 1 on the sample generators' scenes (rendered in memory), and the data of
# its Figure 2 (samples per pixel); figure2.sh runs them. Only fpc::core and fpc_samples: they
# run where OpenImageIO is not installed.
if(TARGET fpc_samples)
  add_executable(fpc_table1 table1.cpp)
  target_link_libraries(fpc_table1 PRIVATE fpc_samples)
  fpc_set_warnings(fpc_table1)
endif()
add_executable(fpc_spp_histogram spp_histogram.cpp)
target_link_libraries(fpc_spp_histogram PRIVATE fpc::core)
fpc_set_warnings(fpc_spp_histogram)

# flatten_filtered's cost over the plain flatten, per filter (CPU and, with a device, GPU).
add_executable(fpc_bench_filtered flatten_filtered_bench.cpp)
target_link_libraries(fpc_bench_filtered PRIVATE fpc::core)
fpc_set_warnings(fpc_bench_filtered)
