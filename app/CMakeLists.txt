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
add_library(vantage_app_lib STATIC ${VANTAGE_CLI_SOURCES} ${VANTAGE_RENDER_GL_FREE_SOURCES})
target_include_directories(vantage_app_lib PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(vantage_app_lib PUBLIC vantage_engine CLI11::CLI11 PRIVATE vantage_warnings)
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
