# Sample programs that write deep EXR files.

# fpc-deep-random: synthetic deep EXRs for benchmarks (usage at the top of deep_random.cpp).
add_executable(fpc-deep-random deep_random.cpp)
target_link_libraries(fpc-deep-random PRIVATE fpc_samples TBB::tbb)
fpc_set_warnings(fpc-deep-random)
install(TARGETS fpc-deep-random RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# The paper's fragment sources (section 4.1): one scene per file, sharing the command line,
# the fragment grouping, the painter's-order beauty and the writing (fpc_samples). The Table 1
# benchmark links the same library to render the scenes in memory.
add_library(fpc_samples STATIC options.cpp noise.cpp fragments.cpp painter.cpp scene.cpp
  raster.cpp sweep.cpp particles.cpp volume.cpp polygon.cpp reyes.cpp)
target_include_directories(fpc_samples PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(fpc_samples PUBLIC fpc::core)
fpc_set_warnings(fpc_samples)

foreach(scene sweep particles volume polygon reyes)
  add_executable(fpc-${scene} ${scene}_main.cpp)
  target_link_libraries(fpc-${scene} PRIVATE fpc_samples)
  fpc_set_warnings(fpc-${scene})
  install(TARGETS fpc-${scene} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endforeach()
