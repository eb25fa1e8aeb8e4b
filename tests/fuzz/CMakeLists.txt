# The libFuzzer harnesses (MACROCAL_FUZZ=ON, clang): one executable per
# reader, fuzz_<name>, from <name>_fuzzer.cc. The same harness bodies are
# linked into fuzz_tests (tests/CMakeLists.txt), which replays the corpora
# and crashes/ in every build.
file(GLOB harnesses CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_fuzzer.cc)
foreach(source ${harnesses})
  get_filename_component(stem ${source} NAME_WE)
  string(REGEX REPLACE "_fuzzer$" "" name ${stem})
  add_executable(fuzz_${name} ${source} fuzz_support.cc)
  target_compile_options(fuzz_${name} PRIVATE ${MACROCAL_WARNINGS})
  target_compile_definitions(fuzz_${name} PRIVATE MACROCAL_FUZZ_MAIN=1)
  target_include_directories(fuzz_${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  target_link_libraries(fuzz_${name} PRIVATE macrocal::plugins)
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
endforeach()
