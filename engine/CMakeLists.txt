# vantage_engine: the pure engine (no GL, no window, no global mutable state).
file(GLOB_RECURSE VANTAGE_ENGINE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(FILTER VANTAGE_ENGINE_SOURCES EXCLUDE REGEX "/io/gdal/")  # the GDAL module, below
find_package(OpenMesh REQUIRED)   # OpenMeshCore: TriMesh for engine/meshing.h
add_library(vantage_engine STATIC ${VANTAGE_ENGINE_SOURCES})
target_include_directories(vantage_engine PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(vantage_engine PUBLIC glm::glm Threads::Threads nlohmann_json::nlohmann_json
                      OpenMeshCore
                      PRIVATE vantage_warnings)
# No errno from sqrt & co (nothing reads it): lets the sweep kernels vectorise (engine/terrain.cpp).
target_compile_options(vantage_engine PRIVATE -fno-math-errno)

# ---- raster I/O (engine/io/raster_io.cpp) ----------------------------------------------------
# GeoTIFFs through libtiff (engine/io/geotiff.cpp); stb_image reads PNG heightmaps; GDAL is in a
# separate module (engine/io/gdal/, libvantage_gdal.so) that raster_io loads with dlopen only when
# a raster needs it (engine/io/gdal_backend.h): the engine and the binaries do not link GDAL.
find_package(PkgConfig REQUIRED)
pkg_check_modules(VANTAGE_STB REQUIRED IMPORTED_TARGET stb)
pkg_check_modules(VANTAGE_TIFF REQUIRED IMPORTED_TARGET libtiff-4)
target_link_libraries(vantage_engine PRIVATE PkgConfig::VANTAGE_STB PkgConfig::VANTAGE_TIFF ${CMAKE_DL_LIBS})

find_package(GDAL REQUIRED)
add_library(vantage_gdal MODULE ${CMAKE_CURRENT_SOURCE_DIR}/io/gdal/gdal_backend.cpp)
target_include_directories(vantage_gdal PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(vantage_gdal PRIVATE GDAL::GDAL glm::glm nlohmann_json::nlohmann_json vantage_warnings)
set_target_properties(vantage_gdal PROPERTIES PREFIX "lib" LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib
                      CXX_VISIBILITY_PRESET hidden)
add_dependencies(vantage_engine vantage_gdal)  # whatever links the engine can find the module
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/io/raster_io.cpp PROPERTIES COMPILE_DEFINITIONS
                            "VANTAGE_GDAL_MODULE_BUILD_PATH=\"$<TARGET_FILE:vantage_gdal>\"")
# ---- end raster I/O ---------------------------------------------------------------------------
