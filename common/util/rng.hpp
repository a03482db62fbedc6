// A portable random source for the seeded symmetry breaking: std::mt19937_64
// is specified bit for bit by the standard, but std::normal_distribution is
// not, so the normal deviates are drawn here (Box-Muller) to make a seed give
// the same numbers with every compiler and library.
#pragma once

#include <cmath>
#include <cstdint>
#include <numbers>
#include <random>

namespace og {

class PortableNormal {
 public:
  explicit PortableNormal(std::uint64_t seed) : gen_(seed) {}

  double operator()() {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    // uniform in (0, 1]: 53 random bits
    const double u1 = (static_cast<double>(gen_() >> 11) + 1.0) * 0x1.0p-53;
    const double u2 = static_cast<double>(gen_() >> 11) * 0x1.0p-53;
    const double r = std::sqrt(-2.0 * std::log(u1));
    const double a = 2.0 * std::numbers::pi * u2;
    spare_ = r * std::sin(a);
    has_spare_ = true;
    return r * std::cos(a);
  }

 private:
  std::mt19937_64 gen_;
  double spare_ = 0.0;
  bool has_spare_ = false;
};

}  // namespace og
