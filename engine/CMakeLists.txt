# vantage_engine: the pure engine (no GL, no window, no global mutable state).
file(GLOB_RECURSE VANTAGE_ENGINE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
find_package(OpenMesh REQUIRED)   # OpenMeshCore: TriMesh for engine/meshing.h
add_library(vantage_engine STATIC ${VANTAGE_ENGINE_SOURCES})
target_include_directories(vantage_engine PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(vantage_engine PUBLIC glm::glm Threads::Threads nlohmann_json::nlohmann_json
                      OpenMeshCore
                      PRIVATE vantage_warnings)
# No errno from sqrt & co (nothing reads it): lets the sweep kernels vectorise (engine/terrain.cpp).
target_compile_options(vantage_engine PRIVATE -fno-math-errno)

# ---- raster I/O (engine/io/raster_io.cpp) ----------------------------------------------------
# GDAL reads DEMs / writes viewsheds (PUBLIC: tests and benchmarks call GDAL directly too);
# stb_image (libstb-dev, pkg-config `stb`) reads PNG heightmaps.
find_package(GDAL REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(VANTAGE_STB REQUIRED IMPORTED_TARGET stb)
target_link_libraries(vantage_engine PUBLIC GDAL::GDAL PRIVATE PkgConfig::VANTAGE_STB)
# ---- end raster I/O ---------------------------------------------------------------------------
