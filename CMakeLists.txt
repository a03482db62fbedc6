cmake_minimum_required(VERSION 3.22)
project(opinion_game VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(OG_BUILD_TESTS "Build the unit and integration tests" ON)
option(OG_BUILD_BENCHMARKS "Build the Google Benchmark executables" ON)

add_compile_options(-Wall -Wextra -Wpedantic)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(NLopt REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(CLI11 REQUIRED)
find_package(spdlog REQUIRED)
find_program(GNUPLOT_EXECUTABLE gnuplot)
if(NOT GNUPLOT_EXECUTABLE)
  message(WARNING "gnuplot not found: episode.png will not be drawn")
  set(GNUPLOT_EXECUTABLE "gnuplot")
endif()

# each target's headers, and only they, on the include path of what links it
include(cmake/og_headers.cmake)

add_subdirectory(idl)
add_subdirectory(common)
add_subdirectory(world)
add_subdirectory(agents)

if(OG_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(OG_BUILD_BENCHMARKS)
  add_subdirectory(tests/bench)
endif()
