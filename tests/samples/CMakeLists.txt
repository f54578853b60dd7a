# The sample generators (samples/) run as programs: flatten of each deep file against the
# beauty the generator composited itself, stock exrheader/oiiotool on the files, determinism.
fpc_add_test(samples_test SOURCES generators_test.cpp)
target_compile_definitions(samples_test PRIVATE FPC_SAMPLES_DIR="$<TARGET_FILE_DIR:fpc-sweep>")
add_dependencies(samples_test fpc-sweep fpc-particles fpc-volume fpc-polygon fpc-reyes)

# Parts of the generators' shared library on their own.
fpc_add_test(samples_raster_test SOURCES raster_test.cpp LIBS fpc_samples)

# The Table 1 benchmark at its small size: it runs, prints every row, and its printed
# generator commands rebuild its inputs.
if(TARGET fpc_table1)
  target_compile_definitions(samples_test PRIVATE FPC_TABLE1_PATH="$<TARGET_FILE:fpc_table1>")
  add_dependencies(samples_test fpc_table1)
endif()
