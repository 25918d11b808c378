# ctest "consumer": installs a build into a fresh prefix, builds tests/consumer against it with
# find_package(vantage) and runs it. cmake -DBUILD_DIR=... -DWORK_DIR=... -DGENERATOR=...
#   -DCXX_COMPILER=... -DBUILD_TYPE=... -P check.cmake
foreach(v BUILD_DIR WORK_DIR SOURCE_DIR GENERATOR CXX_COMPILER)
  if(NOT DEFINED ${v})
    message(FATAL_ERROR "check.cmake: ${v} is not set")
  endif()
endforeach()
file(REMOVE_RECURSE ${WORK_DIR})
set(prefix ${WORK_DIR}/prefix)

function(step what)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE out)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "consumer: ${what} failed (${rc}):\n${out}")
  endif()
  set(step_output "${out}" PARENT_SCOPE)
endfunction()

step("cmake --install" ${CMAKE_COMMAND} --install ${BUILD_DIR} --prefix ${prefix})
foreach(f bin/vantage include/vantage/engine/grid.h include/vantage/engine/io/raster_io.h
          lib/cmake/vantage/vantage-config.cmake lib/cmake/vantage/vantage-config-version.cmake)
  if(NOT EXISTS ${prefix}/${f})
    message(FATAL_ERROR "consumer: the install has no ${f}")
  endif()
endforeach()
file(GLOB_RECURSE libs RELATIVE ${prefix} ${prefix}/lib*/libvantage_engine.a ${prefix}/lib*/vantage/libvantage_gdal.so)
list(LENGTH libs n)
if(NOT n EQUAL 2)
  message(FATAL_ERROR "consumer: expected libvantage_engine.a and vantage/libvantage_gdal.so in the install, found: ${libs}")
endif()

# Configured against the install prefix alone: the build tree's package registry is not looked at.
step("configure" ${CMAKE_COMMAND} -S ${SOURCE_DIR}/tests/consumer -B ${WORK_DIR}/build -G ${GENERATOR}
     -DCMAKE_CXX_COMPILER=${CXX_COMPILER} -DCMAKE_BUILD_TYPE=${BUILD_TYPE} -DCMAKE_PREFIX_PATH=${prefix}
     -DCMAKE_FIND_USE_PACKAGE_REGISTRY=OFF)
string(FIND "${step_output}" "from ${prefix}/" at)
if(at LESS 0)
  message(FATAL_ERROR "consumer: find_package(vantage) did not take the installed package:\n${step_output}")
endif()
step("build" ${CMAKE_COMMAND} --build ${WORK_DIR}/build)
step("run" ${WORK_DIR}/build/consumer)
message(STATUS "consumer: ${step_output}")
if(NOT step_output MATCHES "behind hidden .*front visible .*above visible")
  message(FATAL_ERROR "consumer: unexpected output: ${step_output}")
endif()

# The installed binary finds the installed GDAL module (lib/vantage/, relative to bin/), not the
# build tree's: an Esri ASCII grid is read through GDAL, and the loader's trace names the file.
file(WRITE ${WORK_DIR}/dem.asc "ncols 4\nnrows 3\nxllcorner 0\nyllcorner 0\ncellsize 10\n"
     "1 2 3 4\n5 6 7 8\n9 10 11 12\n")
step("installed vantage viewshed" ${CMAKE_COMMAND} -E env --unset=VANTAGE_GDAL_MODULE LD_DEBUG=files
     ${prefix}/bin/vantage viewshed ${WORK_DIR}/dem.asc --observer-cell 1,1 --out ${WORK_DIR}/v.asc)
if(NOT step_output MATCHES "file=${prefix}/lib[^ ]*/vantage/libvantage_gdal.so")
  message(FATAL_ERROR "consumer: the installed vantage did not load the installed GDAL module:\n${step_output}")
endif()
if(NOT EXISTS ${WORK_DIR}/v.asc)
  message(FATAL_ERROR "consumer: the installed vantage wrote no viewshed")
endif()
file(REMOVE_RECURSE ${WORK_DIR})
