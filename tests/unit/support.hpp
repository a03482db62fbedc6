// What the unit tests share: the source tree's files by path and the
// shipped scenarios (support_record.hpp: two episode records compared bit
// for bit, for the tests that link og_record). Header only: every
// test executable has OG_SOURCE_DIR (tests/CMakeLists.txt, og_unit_test).
#pragma once

#include <gtest/gtest.h>

#include <cstddef>
#include <string>

#include "scenario/scenario.hpp"

namespace og::test {

// A file of the source tree by its path from the top, e.g. "deploy/dds/profiles.xml".
inline std::string source_path(const std::string& relative) {
  return std::string(OG_SOURCE_DIR) + "/" + relative;
}

// A shipped scenario, deploy/scenarios/FILE.
inline std::string scenario_path(const std::string& file) {
  return source_path("deploy/scenarios/" + file);
}
inline Scenario load_shipped(const std::string& file) {
  return load_scenario_file(scenario_path(file));
}

}  // namespace og::test
