find_package(GTest REQUIRED)
include(GoogleTest)

# One test executable per concept of common/, so a failure names the concept.
function(og_unit_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
    OG_SOURCE_DIR="${PROJECT_SOURCE_DIR}" OG_BINARY_DIR="${PROJECT_BINARY_DIR}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endfunction()

add_subdirectory(unit)
add_subdirectory(integration)
