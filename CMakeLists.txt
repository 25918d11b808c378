cmake_minimum_required(VERSION 3.20)
project(vantage VERSION 0.1.0 LANGUAGES C CXX)

# Vantage: visibility in an implicit (level set) framework.
# Everything comes from Debian packages (scripts/install-deps); nothing is downloaded here.

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
list(APPEND CMAKE_MODULE_PATH ${PROJECT_SOURCE_DIR}/cmake)

option(VANTAGE_NATIVE "Tune for the building machine (-march=native) in Release" ON)
option(VANTAGE_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(VANTAGE_BUILD_APP "Build the vantage binary (GUI + commands)" ON)
option(VANTAGE_BUILD_TESTS "Build the doctest tests" ON)
option(VANTAGE_BUILD_BENCH "Build the Google Benchmark benchmarks" ON)
option(VANTAGE_FUZZ "Build the libFuzzer targets of tests/fuzz (clang, with ASan + UBSan; scripts/fuzz)" OFF)

# Flags for our own targets only (third-party code is compiled without them).
add_library(vantage_warnings INTERFACE)
target_compile_options(vantage_warnings INTERFACE -Wall -Wextra -Wpedantic $<$<CXX_COMPILER_ID:GNU>:-Wshadow=local>)
if(CMAKE_BUILD_TYPE STREQUAL "Release")
  target_compile_options(vantage_warnings INTERFACE -O3)
  if(VANTAGE_NATIVE)
    target_compile_options(vantage_warnings INTERFACE -march=native)
  endif()
endif()
if(VANTAGE_SANITIZE)
  # Global on purpose: everything in the process (glad, tests, app) is instrumented alike.
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
  # GCC 12's -Wmaybe-uninitialized misfires under ASan inside OpenMesh's PropertyT<T>::push_back
  # (data_.push_back(T()), VectorT's default constructor deliberately leaves its components
  # uninitialised): a middle-end warning located in libstdc++'s construct_at, so no pragma around
  # the include reaches it. Off for the sanitizer build only; the Release build keeps it.
  target_compile_options(vantage_warnings INTERFACE $<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>)
endif()

if(VANTAGE_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "VANTAGE_FUZZ needs clang (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_C_COMPILER=clang (scripts/fuzz does)")
  endif()
  # Everything is checked alike (ASan + UBSan, as VANTAGE_SANITIZE); libFuzzer's coverage
  # instrumentation (VANTAGE_FUZZ_COVERAGE) goes only where the fuzzer should steer by it: the
  # loaders (engine/io, engine/trajectory.cpp, engine/scene.cpp), the command line's readers
  # (vantage_app_lib) and the fuzz targets. So one build can run the tests and the fuzz targets
  # (scripts/test builds build-asan so): instrumenting everything for coverage made the sanitizer
  # tests 1.6x slower (463 s against 291 s for ctest -LE gl).
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
  set(VANTAGE_FUZZ_COVERAGE -fsanitize=fuzzer-no-link)
endif()

include(GNUInstallDirs)   # bin/, lib/, include/ for `cmake --install` and the .deb (see the end)

find_package(Threads REQUIRED)
# MPI (Open MPI from Debian: openmpi-bin, libopenmpi-dev): `mpirun -np N vantage viewshed DEM
# --observers F` splits the observers across ranks (app/cli/mpi_ranks.h, docs/scale.md). On by
# default when found; without it the same commands run as one process. Only the C API is used.
set(MPI_CXX_SKIP_MPICXX ON)
find_package(MPI COMPONENTS CXX QUIET)
option(VANTAGE_MPI "Link MPI into the vantage binary: mpirun splits viewshed --observers across ranks" ${MPI_CXX_FOUND})
if(VANTAGE_MPI AND NOT MPI_CXX_FOUND)
  message(FATAL_ERROR "VANTAGE_MPI is ON but MPI (C++) was not found: install openmpi-bin libopenmpi-dev (scripts/install-deps) or configure with -DVANTAGE_MPI=OFF")
endif()
find_package(glm REQUIRED)
find_package(nlohmann_json REQUIRED)

include(EmbedShaders)   # vantage_embed_shaders(<target> ...): shaders/*.vert|frag -> vantage_shaders.h

add_subdirectory(engine)
if(VANTAGE_BUILD_APP)
  add_subdirectory(third_party)   # glad (generated at build time), vantage_gui_deps
  # app/ is written separately; until it exists the engine (and its tests) still configure and build.
  if(EXISTS ${PROJECT_SOURCE_DIR}/app/CMakeLists.txt)
    add_subdirectory(app)
  else()
    message(STATUS "vantage: app/CMakeLists.txt not present yet; building the engine only")
  endif()
elseif(VANTAGE_FUZZ)
  add_subdirectory(app)   # vantage_app_lib only (the command line's readers), no GUI
endif()
if(VANTAGE_FUZZ)
  add_subdirectory(tests/fuzz)   # one libFuzzer executable per loader
endif()
if(VANTAGE_BUILD_TESTS OR VANTAGE_BUILD_BENCH)
  if(VANTAGE_BUILD_TESTS)
    enable_testing()
  endif()
  add_subdirectory(tests)   # tests/engine, tests/app (doctest); tests/bench (Google Benchmark)
endif()

# ---- install, package, consume ------------------------------------------------------------------
# `cmake --install build --prefix P` installs the `vantage` binary (app/CMakeLists.txt), the GDAL
# module, the engine library and its headers (engine/CMakeLists.txt), and this CMake package:
#   find_package(vantage) -> the imported target vantage::engine, with its dependencies found by
#   P/lib/cmake/vantage/vantage-config.cmake (cmake/vantage-config.cmake.in).
# `cpack -G DEB` (in the build directory) packs the same files into a Debian package whose
# Depends are computed by dpkg-shlibdeps from the libraries the binaries actually link.
include(CMakePackageConfigHelpers)
set(VANTAGE_CMAKE_INSTALL_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/vantage)
set(VANTAGE_GDAL_MODULE_INSTALL_PATH ${CMAKE_INSTALL_LIBDIR}/vantage/libvantage_gdal.so)
install(EXPORT vantage-targets NAMESPACE vantage:: FILE vantage-targets.cmake
        DESTINATION ${VANTAGE_CMAKE_INSTALL_DIR} COMPONENT development)
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/vantage-config.cmake.in
                              ${PROJECT_BINARY_DIR}/vantage-config.cmake
                              INSTALL_DESTINATION ${VANTAGE_CMAKE_INSTALL_DIR}
                              PATH_VARS VANTAGE_GDAL_MODULE_INSTALL_PATH CMAKE_INSTALL_INCLUDEDIR)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/vantage-config-version.cmake
                                 VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/vantage-config.cmake ${PROJECT_BINARY_DIR}/vantage-config-version.cmake
        DESTINATION ${VANTAGE_CMAKE_INSTALL_DIR} COMPONENT development)

set(CPACK_PACKAGE_NAME vantage)
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "Visibility in a level set framework: viewer, command line and engine library")
set(CPACK_PACKAGE_CONTACT "Vantage developers <vantage@localhost>")
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)           # vantage_0.1.0_amd64.deb
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)            # Depends from dpkg-shlibdeps (package dpkg-dev)
# The engine's headers include these; they matter only to programs built against the library.
set(CPACK_DEBIAN_PACKAGE_SUGGESTS "libglm-dev, nlohmann-json3-dev, libopenmesh-dev, libtiff-dev, libstb-dev")
include(CPack)
