# Google Benchmark programs (not run by ctest: speed is shown by benchmarks,
# never by timed tests). Run e.g. build/release/tests/benchmarks/joint_fit_benchmark.
find_package(benchmark REQUIRED)
add_executable(joint_fit_benchmark joint_fit_benchmark.cc)
target_compile_options(joint_fit_benchmark PRIVATE ${MACROCAL_WARNINGS})
target_link_libraries(joint_fit_benchmark PRIVATE macrocal::plugins benchmark::benchmark)

# Reading observation CSV (core/src/csv, the pair reader); see the file.
add_executable(parse_benchmark parse_benchmark.cc)
target_compile_options(parse_benchmark PRIVATE ${MACROCAL_WARNINGS})
target_link_libraries(parse_benchmark PRIVATE macrocal::core benchmark::benchmark)
