// Two episode records compared bit for bit, for the unit tests that link
// og_record (support.hpp has what every test shares).
#pragma once

#include <gtest/gtest.h>

#include <cstddef>

#include "record/record.hpp"

namespace og::test {

// Every row of two records (states, controls, opinions, attention, PoI) and
// their final states, bit for bit: operator== on doubles, no tolerance.
inline void expect_identical(const EpisodeRecord& a, const EpisodeRecord& b) {
  ASSERT_EQ(a.steps.size(), b.steps.size());
  for (std::size_t k = 0; k < a.steps.size(); ++k) {
    const StepRecord &ra = a.steps[k], &rb = b.steps[k];
    ASSERT_EQ(ra.x.size(), rb.x.size()) << "step " << k;
    ASSERT_EQ(ra.u.size(), rb.u.size()) << "step " << k;
    ASSERT_EQ(ra.z.size(), rb.z.size()) << "step " << k;
    ASSERT_EQ(ra.lambda.size(), rb.lambda.size()) << "step " << k;
    ASSERT_EQ(ra.poi.size(), rb.poi.size()) << "step " << k;
    for (std::size_t i = 0; i < ra.x.size(); ++i) {
      EXPECT_TRUE(ra.x[i] == rb.x[i]) << "x, step " << k << " car " << i;
      EXPECT_TRUE(ra.u[i] == rb.u[i]) << "u, step " << k << " car " << i;
    }
    for (std::size_t i = 0; i < ra.z.size(); ++i) {
      EXPECT_TRUE(ra.z[i] == rb.z[i]) << "z, step " << k << " agent " << i;
      EXPECT_EQ(ra.lambda[i], rb.lambda[i]) << "lambda, step " << k << " agent " << i;
      EXPECT_EQ(ra.poi[i], rb.poi[i]) << "poi, step " << k << " agent " << i;
    }
  }
  ASSERT_EQ(a.final_state.size(), b.final_state.size());
  for (std::size_t i = 0; i < a.final_state.size(); ++i) {
    EXPECT_TRUE(a.final_state[i] == b.final_state[i]) << "final state, car " << i;
  }
}

}  // namespace og::test
