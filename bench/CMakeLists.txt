# Benchmarks. bench/flatten_vs_oiiotool.sh is a script (fpctool against oiiotool); the GPU
# benchmarks (Figure 4, sort methods, file to file) are programs in gpu/.
if(FPC_HAVE_CUDA)
  add_subdirectory(gpu)
endif()
