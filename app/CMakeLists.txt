# The `vantage` binary (build/bin/vantage) and vantage_app_lib, the command implementations
# (app/cli/*), which the tests in tests/app link as well.
find_package(CLI11 REQUIRED)

file(GLOB VANTAGE_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/common/*.cpp)
# The GL-free parts of app/render (colour maps, cameras) are compiled here, not into vantage_gui
# (app/gui/CMakeLists.txt leaves them out): the command line and the GL-free tests
# (tests/app/test_colormap.cpp, test_camera.cpp) use them without GL.
set(VANTAGE_RENDER_GL_FREE_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/render/colormap.cpp
    ${CMAKE_CURRENT_SOURCE_DIR}/render/camera.cpp)
# The fuzz build (VANTAGE_FUZZ without VANTAGE_BUILD_APP) links vantage_app_lib into
# tests/fuzz/fuzz_points_file only, for the points / observers readers (query.cpp,
# observers_cli.cpp, viewshed.cpp and what they call). The command implementations nothing there
# reaches (checked with nm on the fuzz build's objects: no symbol of these files is needed) are
# left out of that build, which spares it their clang + ASan + coverage compile (~75 CPU-s of the
# CI's fuzz stage). If a reader ever comes to call into one of them, fuzz_points_file fails to link
# and the file goes back in here.
if(VANTAGE_FUZZ AND NOT VANTAGE_BUILD_APP)
  list(FILTER VANTAGE_CLI_SOURCES EXCLUDE REGEX "/cli/(contours|gui_options|solve|track)\\.cpp$")
  set(VANTAGE_RENDER_GL_FREE_SOURCES "")
endif()
add_library(vantage_app_lib STATIC ${VANTAGE_CLI_SOURCES} ${VANTAGE_RENDER_GL_FREE_SOURCES})
# Unity build, batches of 6 files: 9 of these files include CLI11 (through cli/common.h), whose
# header-only 2.1 emits its validators' code in every translation unit (~5 s per file at -O3, ~7 s
# under ASan, measured with -ftime-report: most of it code generation, so a precompiled header does
# not help). Batched, CLI11 is compiled about twice instead of nine times. The files' anonymous
# namespaces share a translation unit within a batch (checked with nm on the separate objects); the
# two names they have in common (solveD in
# solve/multilevel_cli, listsOf in contours/track) differ in arity, so every call still resolves to
# its own file's function. VANTAGE_UNITY_APP=OFF compiles the files one by one.
option(VANTAGE_UNITY_APP "Compile vantage_app_lib as a unity build (batches of 6 files)" ON)
if(VANTAGE_UNITY_APP)
  set_target_properties(vantage_app_lib PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 6)
  # app/render's two files both define an anonymous kPi; they are small and stay separate.
  if(VANTAGE_RENDER_GL_FREE_SOURCES)
    set_source_files_properties(${VANTAGE_RENDER_GL_FREE_SOURCES} TARGET_DIRECTORY vantage_app_lib
                                PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
  endif()
endif()
target_include_directories(vantage_app_lib PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(vantage_app_lib PUBLIC vantage_engine CLI11::CLI11 PRIVATE vantage_warnings)
# libFuzzer's coverage: the command line's readers are fuzzed (see VANTAGE_FUZZ_COVERAGE in the top
# CMakeLists.txt; empty without VANTAGE_FUZZ).
target_compile_options(vantage_app_lib PRIVATE ${VANTAGE_FUZZ_COVERAGE})
if(VANTAGE_MPI)
  # cli/mpi_ranks.cpp calls MPI (its one-rank fallback otherwise); MPI's headers come as SYSTEM
  # includes of the imported target, so our warnings do not apply to them.
  target_link_libraries(vantage_app_lib PRIVATE MPI::MPI_CXX)
  target_compile_definitions(vantage_app_lib PRIVATE VANTAGE_HAVE_MPI=1)
endif()

# The fuzz build (VANTAGE_FUZZ without VANTAGE_BUILD_APP) needs vantage_app_lib alone: the
# points/observers readers live here (tests/fuzz/fuzz_points_file.cpp).
if(NOT VANTAGE_BUILD_APP)
  return()
endif()

# ---- GUI: app/gui + app/render -> vantage_gui (the `gui` and `render` commands) ----
add_subdirectory(gui)
# ---- end GUI ----

add_executable(vantage main.cpp)
target_link_libraries(vantage PRIVATE vantage_app_lib vantage_engine CLI11::CLI11 vantage_warnings)
target_link_libraries(vantage PRIVATE vantage_gui)
install(TARGETS vantage RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT runtime)  # see ../CMakeLists.txt
