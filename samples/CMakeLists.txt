# Sample programs that write deep EXR files.

# fpc-deep-random: synthetic deep EXRs for benchmarks (usage at the top of deep_random.cpp).
add_executable(fpc-deep-random deep_random.cpp)
target_link_libraries(fpc-deep-random PRIVATE fpc::core TBB::tbb)
fpc_set_warnings(fpc-deep-random)
install(TARGETS fpc-deep-random RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
