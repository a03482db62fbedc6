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

option(OG_WERROR "Treat compiler warnings as errors (on in the CI build, deploy/test.sh)" OFF)

add_compile_options(-Wall -Wextra -Wpedantic)
if(OG_WERROR)
  add_compile_options(-Werror)
endif()

# AddressSanitizer (with its leak check) and UndefinedBehaviorSanitizer, every
# finding fatal, at -O1 (after the build type's -O, so it wins): the CI's
# sanitizer run of the unit tier (deploy/test.sh, in build-asan/)
option(OG_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
if(OG_SANITIZE)
  set(og_sanitizers -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_compile_options(${og_sanitizers} -O1 -g1)
  add_link_options(${og_sanitizers})
  # Eigen picks its aligned allocator by __SANITIZE_ADDRESS__: one choice for
  # every file, instrumented or not, or memory allocated in one is freed as
  # the other kind
  add_compile_definitions(EIGEN_MALLOC_ALREADY_ALIGNED=0)
endif()
# Files that instantiate the fixed-size iLQ engines (blocks up to 20 x 20,
# unrolled) take many minutes each to compile instrumented: with OG_SANITIZE
# they are compiled without the sanitizers, and the code around them is checked.
function(og_unsanitized)
  if(OG_SANITIZE)
    set_source_files_properties(${ARGN} DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}
      PROPERTIES COMPILE_OPTIONS "-fno-sanitize=all")
  endif()
endfunction()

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
# og_headers(<target> <PUBLIC|INTERFACE|PRIVATE> [SYSTEM] [BASE <dir>] <path>...)
#
# Puts the headers of <target> on its include path, and (PUBLIC, INTERFACE) on
# the include path of whatever links it, and nothing else of the source tree:
# each <path> (a folder or a file, relative to BASE, default the current source
# folder) gets a symbolic link of the same relative name in a build-tree folder
# of its own, ${CMAKE_BINARY_DIR}/include/<target>/, and that folder is the
# include directory. So `#include "cost/player_cost.hpp"` resolves where the
# target links og_cost (directly, or through a PUBLIC/INTERFACE link) and
# fails to compile anywhere else: the layers of common/README.md are the link
# lines, and the link lines are what the compiler allows.
# tests/unit/layers.sh checks the includes against these folders and the link
# graph without compiling; deploy/layers.sh prints the graph.
function(og_headers target scope)
  cmake_parse_arguments(PARSE_ARGV 2 arg "SYSTEM" "BASE" "")
  if(NOT arg_BASE)
    set(arg_BASE ${CMAKE_CURRENT_SOURCE_DIR})
  endif()
  set(root ${CMAKE_BINARY_DIR}/include/${target})
  # the first call for a target in this configure starts its folder afresh,
  # so a path no longer exposed does not stay reachable through a stale link
  get_property(started GLOBAL PROPERTY OG_HEADERS_STARTED_${target})
  if(NOT started)
    file(REMOVE_RECURSE ${root})
    file(MAKE_DIRECTORY ${root})
    set_property(GLOBAL PROPERTY OG_HEADERS_STARTED_${target} TRUE)
  endif()
  foreach(path IN LISTS arg_UNPARSED_ARGUMENTS)
    get_filename_component(parent ${root}/${path} DIRECTORY)
    file(MAKE_DIRECTORY ${parent})
    # the generated IDL headers do not exist yet at configure time: a link to
    # a path still to be written is fine
    file(CREATE_LINK ${arg_BASE}/${path} ${root}/${path} SYMBOLIC)
  endforeach()
  if(arg_SYSTEM)
    target_include_directories(${target} SYSTEM ${scope} ${root})
  else()
    target_include_directories(${target} ${scope} ${root})
  endif()
endfunction()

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
