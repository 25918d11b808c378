# libFuzzer targets (VANTAGE_FUZZ, clang): tests/fuzz/fuzz_<loader>.cpp -> bin/fuzz_<loader>, each
# linked with -fsanitize=fuzzer; seed corpora in tests/fuzz/corpus/<loader>/. Run by scripts/fuzz.
file(GLOB VANTAGE_FUZZ_TARGETS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_*.cpp)
foreach(src IN LISTS VANTAGE_FUZZ_TARGETS)
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(${name} PRIVATE vantage_engine vantage_warnings)
  target_compile_options(${name} PRIVATE ${VANTAGE_FUZZ_COVERAGE})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
endforeach()
# The command line's readers (points / observers files) are in vantage_app_lib.
target_link_libraries(fuzz_points_file PRIVATE vantage_app_lib)
