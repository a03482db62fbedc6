// Settings of the opinion dynamics (model.md section 5; paper eqs. 10-12)
// and of the explicit symmetry breaking of the initial opinions (9.2).
#pragma once

#include <cstdint>
#include <span>

#include "util/fields.hpp"

namespace og {

enum class GinodForm {
  Operational,  // the authors' row-standardised form (model.md section 5, produced the figures)
  Paper         // eq. 10, Euler step about the neutral opinion (the reading of model.md 9.7)
};
inline std::span<const EnumName<GinodForm>> enum_names(GinodForm) {
  static constexpr EnumName<GinodForm> k[] = {{"operational", GinodForm::Operational},
                                              {"paper", GinodForm::Paper}};
  return k;
}

enum class PoiForm {
  Operational,  // softmax(standardise(v)) ratio, capped (authors)
  Paper         // eq. 11 with the raw subgame values, capped
};
inline std::span<const EnumName<PoiForm>> enum_names(PoiForm) {
  static constexpr EnumName<PoiForm> k[] = {{"operational", PoiForm::Operational},
                                            {"paper", PoiForm::Paper}};
  return k;
}

// How the robust value bias compares agent i's expected values vbar^i of its
// own options (Ginod::value_bias).
enum class ValueBiasForm {
  Standardised,  // -kappa standardise(vbar): each option against the mean of all
  BestRival      // -kappa d / sqrt(d^2 + 4 eps), d_l = vbar_l - min over m != l of vbar_m
};
inline std::span<const EnumName<ValueBiasForm>> enum_names(ValueBiasForm) {
  static constexpr EnumName<ValueBiasForm> k[] = {{"standardised", ValueBiasForm::Standardised},
                                                  {"best_rival", ValueBiasForm::BestRival}};
  return k;
}

struct GinodConfig {
  GinodForm form = GinodForm::Operational;
  PoiForm poi_form = PoiForm::Operational;
  int lookahead = 5;             // L: values compare x with xbar[L]
  double damping = 0.1;          // d
  double bias = 0.0;             // b
  double std_epsilon = 1e-5;     // inside the standardisation sqrt(var + eps)
  double attention_decay = 0.5;  // m
  double attention_gain = 0.8;   // rho
  double lambda0 = 0.0;
  double poi_cap = 10.0;
  double poi_opinion_norm_cutoff = 10.0;  // PoI = 1 while ||z^i|| > this
  double formed_threshold = 0.9;          // opinion formed: max softmax > this
  // robust model (off = the authors' behaviour: value_bias 0, substeps 1)
  double value_bias = 1.0;  // kappa of the value bias (Ginod::value_bias)
  ValueBiasForm value_bias_form = ValueBiasForm::BestRival;
  int substeps = 10;  // Euler steps of dt / substeps per opinion step

  template <class Self, class V>
  static void fields(Self& s, V& v) {
    v({"form",
       "operational: the authors' row-standardised form (produced the figures); "
       "paper: eq. 10, an Euler step about the neutral opinion"},
      s.form);
    v({"poi_form",
       "operational: softmax of standardised values, capped; paper: eq. 11 on raw "
       "values"},
      s.poi_form);
    v({"lookahead", "L: subgame values compare x with xbar[L] (0 .. solver.horizon - 2)",
       between(0, 1000)},
      s.lookahead);
    v({"damping", "d", non_negative(1e3)}, s.damping);
    v({"bias", "b, inside the saturation", magnitude(1e3)}, s.bias);
    v({"std_epsilon", "standardisation r <- (r - mean) / sqrt(var + eps)", positive(1.0)},
      s.std_epsilon);
    v({"attention_decay", "m in lambda' = -m lambda + rho (PoI - 1)", non_negative(1e3)},
      s.attention_decay);
    v({"attention_gain", "rho", non_negative(1e3)}, s.attention_gain);
    v({"lambda0", "initial attention", non_negative(1e3)}, s.lambda0);
    v({"poi_cap", "the price of indecision is capped at this", between(1.0, 1e6)}, s.poi_cap);
    v({"poi_opinion_norm_cutoff", "PoI = 1 while ||z^i|| exceeds this", positive(1e6)},
      s.poi_opinion_norm_cutoff);
    v({"formed_threshold", "summary: an opinion is formed once max softmax(z) exceeds this",
       open_interval(0.0, 1.0)},
      s.formed_threshold);
    v({"value_bias",
       "robust: kappa of the bias -kappa standardise(expected value of each own option), which "
       "pulls an undecided agent towards its cheaper option; 0 = off (the authors')",
       non_negative(100.0)},
      s.value_bias);
    v({"value_bias_form",
       "robust: standardised: the bias standardises vbar over all own options (with three or "
       "more, one far worse option leaves the better ones almost the same bias); best_rival: "
       "each option against the best of the others, d / sqrt(d^2 + 4 std_epsilon), so the "
       "cheapest gets +kappa, the rest -kappa; the two are equal for two options"},
      s.value_bias_form);
    v({"substeps",
       "robust: the opinion ODE is integrated by this many Euler steps of dt / substeps per "
       "step, so attention cannot make it oscillate; 1 = the authors' single Euler step",
       between(1, 100)},
      s.substeps);
  }
};

// Explicit symmetry breaking (model.md section 9.2): z0 += sigma * n, n a
// standard-normal vector drawn from a portable generator seeded with `seed`.
// start_sigma (m) also moves every car's start position (px, py) by
// start_sigma * n, from a second generator seeded from `seed` (the z0 draws
// stay as they are): a seeded sweep then samples the start too. A draw that
// breaks a rule the written start keeps (on the road, outside the station's
// circles, collision_distance between cars) is drawn again (initial_state in
// episode/problem.hpp). From a tie
// in the physics (two cars level) the opinions' 1e-6 noise alone does not
// sample who goes first; see common/README.md "The robust model".
struct SymmetryBreaking {
  std::uint64_t seed = 0;
  double sigma = 0.0;        // 0 disables it
  double start_sigma = 0.0;  // m; 0: the starts as written

  template <class Self, class V>
  static void fields(Self& s, V& v) {
    v({"seed", "seed of the portable normal generator"}, s.seed);
    v({"sigma", "size of the perturbation of z0 (0: none)", non_negative(1.0)}, s.sigma);
    v({"start_sigma",
       "size (m) of a seeded perturbation of every car's start position px, py (0: none), so "
       "that a sweep samples the start as well as the opinions; a draw that puts a car off the "
       "road or in a circle, or two cars within collision_distance, is drawn again",
       non_negative(5.0)},
      s.start_sigma);
  }
};

}  // namespace og
