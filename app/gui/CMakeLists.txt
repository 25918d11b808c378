# vantage_gui: the interactive viewer and the offscreen renderer (GLFW + Dear ImGui 1.86 +
# OpenGL 3.3 core through glad), from app/gui/*.cpp and app/render/*.cpp. Shaders (shaders/*)
# are embedded at build time (cmake/EmbedShaders.cmake -> vantage_shaders.h).
# Linked into the `vantage` binary (app/CMakeLists.txt); the commands are `gui` and `render`
# (app/gui/gui_commands.h).
file(GLOB VANTAGE_GUI_SOURCES CONFIGURE_DEPENDS
     ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp
     ${PROJECT_SOURCE_DIR}/app/render/*.cpp)
list(REMOVE_ITEM VANTAGE_GUI_SOURCES ${VANTAGE_RENDER_GL_FREE_SOURCES})  # in vantage_app_lib
add_library(vantage_gui STATIC ${VANTAGE_GUI_SOURCES})
target_include_directories(vantage_gui PUBLIC ${PROJECT_SOURCE_DIR})
# vantage_gui_deps is PUBLIC: the headers (app/render/*.h) include <glad/gl.h>.
target_link_libraries(vantage_gui
  PUBLIC vantage_app_lib vantage_engine CLI11::CLI11 vantage_gui_deps
  PRIVATE vantage_warnings)
vantage_embed_shaders(vantage_gui)

# GL tests that drive the viewer directly (tests/app/test_viewer_gl.cpp) link vantage_gui. The test
# targets are created later (tests/ is added after app/), so the link is made at the end of the
# top-level directory.
function(_vantage_gui_link_tests)
  foreach(t IN ITEMS test_viewer_gl test_terrain_gl test_mouse_gl test_contours_gl test_latest_wins_worker test_scene_jobs
                    test_terrain_jobs test_trajectory_recorder test_trajectory_gl test_dynamics_gl
                    test_multi_observer_gl test_mesh_drop_gl test_drag_lod_gl test_drag_lod_jobs)
    if(TARGET ${t})
      target_link_libraries(${t} PRIVATE vantage_gui)
      target_compile_definitions(${t} PRIVATE VANTAGE_HAVE_GUI=1)
    endif()
  endforeach()
endfunction()
cmake_language(DEFER DIRECTORY ${PROJECT_SOURCE_DIR} CALL _vantage_gui_link_tests)
