# filled in by its owner

if(FPC_HAVE_CUDA)
  add_subdirectory(gpu)
endif()
