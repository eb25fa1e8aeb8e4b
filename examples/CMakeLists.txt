# Small programs that use the library directly.
add_executable(calibrate_testbed library/calibrate_testbed.cc)
target_compile_options(calibrate_testbed PRIVATE ${MACROCAL_WARNINGS})
target_link_libraries(calibrate_testbed PRIVATE macrocal::plugins)
