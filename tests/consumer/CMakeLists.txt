# A program outside the project, built against an installed vantage (tests/consumer/check.cmake
# installs the build into a temporary prefix and builds this with CMAKE_PREFIX_PATH set to it).
cmake_minimum_required(VERSION 3.20)
project(vantage_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
find_package(vantage 0.1 REQUIRED)
message(STATUS "consumer: vantage ${vantage_VERSION} from ${vantage_DIR}")
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE vantage::engine)
