# vantage_engine: the pure engine (no GL, no window, no global mutable state).
file(GLOB_RECURSE VANTAGE_ENGINE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(FILTER VANTAGE_ENGINE_SOURCES EXCLUDE REGEX "/io/gdal/")  # the GDAL module, below
find_package(OpenMesh REQUIRED)   # OpenMeshCore: TriMesh for engine/meshing.h
add_library(vantage_engine STATIC ${VANTAGE_ENGINE_SOURCES})
add_library(vantage::engine ALIAS vantage_engine)  # the name consumers of the installed package use
# Headers are included as "engine/grid.h": the repository root in the build tree, include/vantage
# once installed (see the install rules at the end).
target_include_directories(vantage_engine PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>
                           $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/vantage>)
target_link_libraries(vantage_engine PUBLIC glm::glm Threads::Threads nlohmann_json::nlohmann_json
                      OpenMeshCore
                      PRIVATE $<BUILD_INTERFACE:vantage_warnings>)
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
# Where raster_io.cpp looks for the module: the installed layout (relative to the executable:
# bin/ -> lib/vantage/), then this build tree's path.
file(RELATIVE_PATH _vantage_gdal_relative /${CMAKE_INSTALL_BINDIR}
     /${CMAKE_INSTALL_LIBDIR}/vantage/libvantage_gdal.so)
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/io/raster_io.cpp PROPERTIES COMPILE_DEFINITIONS
                            "VANTAGE_GDAL_MODULE_BUILD_PATH=\"$<TARGET_FILE:vantage_gdal>\";VANTAGE_GDAL_MODULE_INSTALL_RELATIVE_PATH=\"${_vantage_gdal_relative}\"")
# ---- end raster I/O ---------------------------------------------------------------------------

# ---- install: the engine as a library (find_package(vantage) -> vantage::engine) ---------------
# The static library, its public headers under include/vantage/engine/ (so consumers include
# "engine/grid.h" as the project does), and the GDAL module in lib/vantage/. The package files
# (vantage-config.cmake, the exported targets) are written by the top-level CMakeLists.txt.
if(VANTAGE_FUZZ)
  # libFuzzer's coverage in the loaders only (see VANTAGE_FUZZ_COVERAGE in the top CMakeLists.txt).
  file(GLOB_RECURSE _vantage_loader_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/io/*.cpp)
  # scene.cpp: a scene file's occluders are built as they are read.
  set_property(SOURCE ${_vantage_loader_sources} ${CMAKE_CURRENT_SOURCE_DIR}/trajectory.cpp
               ${CMAKE_CURRENT_SOURCE_DIR}/scene.cpp
               APPEND PROPERTY COMPILE_OPTIONS ${VANTAGE_FUZZ_COVERAGE})
endif()

set_target_properties(vantage_engine PROPERTIES EXPORT_NAME engine)
if(VANTAGE_SANITIZE)
  # The installed library is instrumented: whatever links it needs the sanitizer runtime (and is
  # compiled alike, so ASan's container annotations agree). The build tree has these globally.
  target_compile_options(vantage_engine INTERFACE
                         $<INSTALL_INTERFACE:-fsanitize=address,undefined;-fno-omit-frame-pointer>)
  target_link_options(vantage_engine INTERFACE $<INSTALL_INTERFACE:-fsanitize=address,undefined>)
endif()
install(TARGETS vantage_engine EXPORT vantage-targets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT development)
# Every header below engine/, whoever added it: the directory is walked at install time.
install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/vantage/engine
        COMPONENT development FILES_MATCHING PATTERN "*.h" PATTERN "gdal" EXCLUDE)
install(TARGETS vantage_gdal LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/vantage COMPONENT runtime)
