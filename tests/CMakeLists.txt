find_package(GTest REQUIRED)
include(GoogleTest)

# Test tiers, as ctest labels (ctest -L unit, deploy/test.sh --quick):
#   unit         fast, in-process, no whole episodes (and no DDS between processes)
#   integration  real processes over DDS (tests/integration)
#   system       whole episodes: sweeps, robustness runs from random starts, real time
# og_unit_tests builds every gtest executable (what the unit tier needs).
add_custom_target(og_unit_tests)

# The gtest cases that run whole episodes (several episodes: random starts,
# seeds; three or more cars; or over half a second), per executable, as a gtest
# filter (patterns joined by ':'): labelled "system", the rest of the
# executable "unit". A new whole-episode case belongs here (or in a suite
# named here), so that the unit tier stays within a minute or two.
set(OG_SYSTEM_TESTS_test_robust
  "RobustE1.RandomStarts*:RobustE2.*:RobustThreeCars.*:RobustLevel.*:RobustReach.ASymmetricContest*")
set(OG_SYSTEM_TESTS_test_sim "SimulatorThreeCars.*:SimulatorE1.DeterministicBitForBit")
set(OG_SYSTEM_TESTS_test_groups
  "GroupedSubgames.AnAgentNeedsOnlyItsOwnGroupsGames:GroupedSubgames.FiveCars*:GroupedSubgames.OneGroupOfEveryCarIsTheExhaustiveGame")

# The sanitizer build (OG_SANITIZE, deploy/test.sh) leaves out the unit tests
# whose subjects are numerics and that the tests it keeps run sanitized as
# well: GiNOD, QMDP and the cost terms plan every step of the agent core's,
# the simulator's and the episode's tests, and the Nash check is test-side
# arithmetic on the same solver. They are the slowest files to compile
# instrumented (about 80 s of the CI's two cores), and the unchecked
# derivatives and closed forms they hold are checked in the normal build.
set(OG_NOT_SANITIZED test_ginod test_qmdp test_cost test_nash)

# One test executable per concept of common/, so a failure names the concept.
function(og_unit_test name)
  if(OG_SANITIZE AND name IN_LIST OG_NOT_SANITIZED)
    # defined (so its link lines stand) but never built or run here
    add_executable(${name} EXCLUDE_FROM_ALL ${ARGN})
    return()
  endif()
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE GTest::gtest_main)
  # the sanitizer build: the test files themselves at -O0 (they compile about
  # a third faster; the libraries they check stay at -O1)
  if(OG_SANITIZE)
    target_compile_options(${name} PRIVATE -O0)
  endif()
  target_compile_definitions(${name} PRIVATE
    OG_SOURCE_DIR="${PROJECT_SOURCE_DIR}" OG_BINARY_DIR="${PROJECT_BINARY_DIR}")
  add_dependencies(og_unit_tests ${name})
  set(system "${OG_SYSTEM_TESTS_${name}}")
  if(system)
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 TEST_FILTER "-${system}"
      PROPERTIES LABELS unit)
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 TEST_FILTER "${system}"
      PROPERTIES LABELS system)
  else()
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS unit)
  endif()
endfunction()

add_subdirectory(unit)
add_subdirectory(integration)
