# The sample generators (samples/) run as programs: flatten of each deep file against the
# beauty the generator composited itself, stock exrheader/oiiotool on the files, determinism.
fpc_add_test(samples_test SOURCES generators_test.cpp)
target_compile_definitions(samples_test PRIVATE FPC_SAMPLES_DIR="$<TARGET_FILE_DIR:fpc-sweep>")
add_dependencies(samples_test fpc-sweep fpc-particles fpc-volume fpc-polygon fpc-reyes)

# Parts of the generators' shared library on their own.
fpc_add_test(samples_raster_test SOURCES raster_test.cpp LIBS fpc_samples)
