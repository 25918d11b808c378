# Tests and benchmarks. Every file is picked up by glob (CONFIGURE_DEPENDS: adding a file re-runs
# configure on the next build); an empty directory simply contributes nothing.
#
#   tests/engine/test_*.cpp  -> one doctest executable per file (name = file stem), links
#                               vantage_engine; ctest label "engine".
#   tests/app/test_*.cpp     -> same, also links vantage_app_lib when that target exists and
#                               depends on the vantage binary; label "cli", or "gl" when the file
#                               name contains "_gl" (those need a display: scripts/test runs them
#                               under xvfb-run; they also link vantage_gui and vantage_gui_deps
#                               when those exist).
#   tests/bench/bench_*.cpp  -> Google Benchmark executables (VANTAGE_BUILD_BENCH), not tests.
#   tests/consumer/          -> ctest install/consumer (label "install"): `cmake --install` of this
#                               build, then a program built against it with find_package(vantage).
#
# Each doctest TEST_CASE becomes its own ctest test (doctest_discover_tests, run at build time).
# Compile definitions available to every test and benchmark:
#   VANTAGE_SOURCE_DIR  the repository root
#   VANTAGE_SHARED_DIR  the shared material next to the repository (paper, data/dems)
#   VANTAGE_BINARY      full path of the built `vantage` executable (only if the target exists)

cmake_path(SET _vantage_shared_dir NORMALIZE "${PROJECT_SOURCE_DIR}/../shared")

find_package(GDAL REQUIRED)  # tests build inputs and references with GDAL

function(_vantage_test_defaults tgt)
  target_compile_definitions(${tgt} PRIVATE
    VANTAGE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    VANTAGE_SHARED_DIR="${_vantage_shared_dir}")
  if(TARGET vantage)
    target_compile_definitions(${tgt} PRIVATE VANTAGE_BINARY="$<TARGET_FILE:vantage>")
    add_dependencies(${tgt} vantage)
  endif()
  # GDAL too: tests and benchmarks build inputs and references with it (the engine loads its own
  # GDAL module on demand and does not link GDAL).
  target_link_libraries(${tgt} PRIVATE vantage_engine vantage_warnings GDAL::GDAL)
endfunction()

if(VANTAGE_BUILD_TESTS)
  find_package(doctest REQUIRED)
  include(doctest)   # doctest_discover_tests (from /usr/lib/cmake/doctest)

  add_library(vantage_doctest_main STATIC ${CMAKE_CURRENT_SOURCE_DIR}/doctest_main.cpp)
  target_link_libraries(vantage_doctest_main PUBLIC doctest::doctest PRIVATE vantage_warnings)

  file(GLOB VANTAGE_ENGINE_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/engine/test_*.cpp)
  file(GLOB VANTAGE_APP_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/app/test_*.cpp)
  list(SORT VANTAGE_ENGINE_TESTS)
  list(SORT VANTAGE_APP_TESTS)
  # tests/app/test_mpi_cli.cpp runs `mpirun -np 2 vantage ...`: only in a build with MPI.
  if(NOT VANTAGE_MPI)
    list(FILTER VANTAGE_APP_TESTS EXCLUDE REGEX "/test_mpi_cli\\.cpp$")
  endif()

  # doctest_discover_tests() always appends "LABELS <suite labels>" after PROPERTIES, which
  # would wipe a label passed through PROPERTIES; so labels are set in a ctest include file
  # that runs after the discovered tests are defined (uses <target>_TESTS).
  set(_vantage_labels_file ${CMAKE_CURRENT_BINARY_DIR}/vantage_test_labels.cmake)
  set(_vantage_labels "")

  # clang builds: one precompiled header (tests/pch.h) per kind of test, built once by a host
  # library and reused by every test of that kind (REUSE_FROM needs the same definitions: the gl
  # tests have VANTAGE_HAVE_GUI from vantage_gui). test_mpi_cli and test_terrain_reference have
  # none (a definition, -fno-math-errno of their own).
  set(_vantage_use_pch OFF)
  if(CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    set(_vantage_use_pch ON)
    file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/pch_host.cpp "// the host of tests/pch.h\n")
    # _vantage_pch_host(HOST LIBS...): a library compiled as a test linking LIBS is, that builds
    # tests/pch.h for them.
    function(_vantage_pch_host host)
      add_library(${host} STATIC ${CMAKE_CURRENT_BINARY_DIR}/pch_host.cpp)
      _vantage_test_defaults(${host})
      target_link_libraries(${host} PRIVATE vantage_doctest_main ${ARGN})
      target_precompile_headers(${host} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/pch.h)
    endfunction()
    _vantage_pch_host(vantage_test_pch_host)
    if(TARGET vantage_gui)
      set(_gl_libs vantage_gui)
      foreach(lib vantage_gui_deps vantage_app_lib)
        if(TARGET ${lib})
          list(APPEND _gl_libs ${lib})
        endif()
      endforeach()
      _vantage_pch_host(vantage_test_pch_host_gl ${_gl_libs})
    endif()
  endif()

  function(_vantage_add_doctest src label)
    get_filename_component(name ${src} NAME_WE)
    # doctest_discover_tests splits test names at ';' (a CMake list separator): each half becomes
    # a ctest test whose filter matches nothing and "passes" without running. Refuse such names.
    file(STRINGS ${src} _bad_names REGEX "TEST_CASE\\(\"[^\"]*;")
    if(_bad_names)
      message(FATAL_ERROR "tests: a TEST_CASE name in ${src} contains ';' (ctest would split it): ${_bad_names}")
    endif()
    if(TARGET ${name})
      message(FATAL_ERROR "tests: two test files are named ${name} (${src})")
    endif()
    add_executable(${name} ${src})
    _vantage_test_defaults(${name})
    target_link_libraries(${name} PRIVATE vantage_doctest_main)
    # Release: a test file's own code (checks, fixtures, brute-force references) at -O1; the engine
    # and the app it tests stay at -O3. The test files then compile in 0.64x the time (334 instead
    # of 521 CPU-s in all, fresh clones; test_viewshed_cli 8.5 -> 6.0 s). Not the files that compare, bit for bit,
    # the engine's result with the same arithmetic compiled in the test file (-O3 fuses
    # multiply-adds, -O1 does not): test_terrain_reference (the frozen kernels), test_level_set and
    # test_trajectory (the primitives' distances).
    # -Wno-maybe-uninitialized: at -O1, GCC 12 misfires inside OpenMesh as it does under ASan (see
    # VANTAGE_SANITIZE in the top CMakeLists.txt); the engine and the app keep the warning.
    if(CMAKE_BUILD_TYPE STREQUAL "Release" AND NOT name MATCHES "^test_(terrain_reference|level_set|trajectory)$")
      set_property(SOURCE ${src} APPEND PROPERTY COMPILE_OPTIONS -O1 $<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>)
    endif()
    if(_vantage_use_pch AND NOT name MATCHES "^test_(mpi_cli|terrain_reference)$")  # (their own flags)
      if(label STREQUAL "gl")
        target_precompile_headers(${name} REUSE_FROM vantage_test_pch_host_gl)
      else()
        target_precompile_headers(${name} REUSE_FROM vantage_test_pch_host)
      endif()
    endif()
    doctest_discover_tests(${name} TEST_PREFIX "${name}/")
    set(_vantage_labels "${_vantage_labels}if(DEFINED ${name}_TESTS)\n  set_tests_properties(\${${name}_TESTS} PROPERTIES LABELS \"${label}\")\nendif()\n" PARENT_SCOPE)
  endfunction()

  foreach(src IN LISTS VANTAGE_ENGINE_TESTS)
    _vantage_add_doctest(${src} engine)
  endforeach()

  if(VANTAGE_APP_TESTS AND NOT TARGET vantage AND NOT TARGET vantage_app_lib)
    message(STATUS "tests: no app in this build (VANTAGE_BUILD_APP=OFF?); tests/app skipped")
    set(VANTAGE_APP_TESTS "")
  endif()
  foreach(src IN LISTS VANTAGE_APP_TESTS)
    get_filename_component(name ${src} NAME_WE)
    if(name MATCHES "_gl")
      set(label gl)
    else()
      set(label cli)
    endif()
    _vantage_add_doctest(${src} ${label})
    if(TARGET vantage_app_lib)
      target_link_libraries(${name} PRIVATE vantage_app_lib)
    endif()
    # The tests that drive the real window with xdotool (tests/app/test_mouse_gl.cpp) read the
    # screen and close the window through Xlib.
    if(name STREQUAL "test_mouse_gl")
      find_package(X11 REQUIRED)
      target_link_libraries(${name} PRIVATE X11::X11)
    endif()
    # GL tests also get the GUI/renderer library and the GL headers (glad, GLFW, ImGui, stb).
    if(label STREQUAL "gl")
      foreach(lib vantage_gui vantage_gui_deps)
        if(TARGET ${lib})
          target_link_libraries(${name} PRIVATE ${lib})
        endif()
      endforeach()
    endif()
  endforeach()

  if(TARGET test_mpi_cli)
    target_compile_definitions(test_mpi_cli PRIVATE VANTAGE_MPIEXEC="${MPIEXEC_EXECUTABLE}")
  endif()

  # The engine as a library: install this build into a temporary prefix, build the ten-line
  # program of tests/consumer against it with find_package(vantage), run it (tests/consumer/check.cmake).
  if(TARGET vantage)
    add_test(NAME install/consumer
             COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${PROJECT_BINARY_DIR} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
                     -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/consumer_work "-DGENERATOR=${CMAKE_GENERATOR}"
                     -DCXX_COMPILER=${CMAKE_CXX_COMPILER} -DBUILD_TYPE=${CMAKE_BUILD_TYPE}
                     -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer/check.cmake)
    set_tests_properties(install/consumer PROPERTIES LABELS install)
  endif()

  file(WRITE ${_vantage_labels_file} "${_vantage_labels}")
  set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${_vantage_labels_file})
endif()

if(VANTAGE_BUILD_BENCH)
  file(GLOB VANTAGE_BENCHES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench/bench_*.cpp)
  if(VANTAGE_BENCHES)
    find_package(benchmark REQUIRED)
    foreach(src IN LISTS VANTAGE_BENCHES)
      get_filename_component(name ${src} NAME_WE)
      add_executable(${name} ${src})
      _vantage_test_defaults(${name})
      # benchmark_main supplies main(); a file that has BENCHMARK_MAIN() itself also links fine.
      target_link_libraries(${name} PRIVATE benchmark::benchmark benchmark::benchmark_main)
      if(TARGET vantage_app_lib)
        target_link_libraries(${name} PRIVATE vantage_app_lib)
      endif()
    endforeach()
  endif()
endif()

# The frozen terrain sweep (tests/bench/terrain_sweep_reference.h) is compiled as the engine
# compiles its kernels (-fno-math-errno, engine/CMakeLists.txt): otherwise GCC contracts some of
# its multiply-adds differently and its bits are not those of the kernel it froze.
foreach(_terrain_ref_user test_terrain_reference bench_viewshed)
  if(TARGET ${_terrain_ref_user})
    target_compile_options(${_terrain_ref_user} PRIVATE -fno-math-errno)
  endif()
endforeach()
