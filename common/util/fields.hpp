// Field lists: every configuration struct lists its fields once, in a static
// member template
//
//   template <class Self, class V> static void fields(Self& self, V& v) {
//     v({"horizon", "stages of each subgame", at_least(2)}, self.horizon);
//     ...
//   }
//
// and every use of "all the fields" is a visitor walked over that list: the
// scenario loader (parsing, bounds, unknown keys), the canonical text the
// scenario digest is taken of, and the printed reference of every key with
// its default (`og_sim --scenario-reference`). A field added to the list is
// parsed, checked, digested and documented; nothing else needs to know it.
//
// Self is the struct or the const struct, so one list serves readers and
// writers. A visitor is called as
//   v(const Field&, T&)                    a value or a nested section
//   v.list(const Field&, std::vector<T>&, init)   a list of sections; init(e, i)
//                                           gives element i its defaults
// where T is double, int, std::uint64_t, bool, std::string, an enum with
// enum_names(), std::vector<double>, a fixed-size Eigen vector, a struct with
// fields() (a section) or std::optional of such a struct.
#pragma once

#include <cstdint>
#include <limits>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

namespace og {

// The closed or open interval a number (or a list's length, or a string's
// length) must lie in.
struct Range {
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  bool lo_open = false;
  bool hi_open = false;

  bool contains(double v) const {
    const bool above = lo_open ? v > lo : v >= lo;
    const bool below = hi_open ? v < hi : v <= hi;
    return above && below;
  }
  bool bounded_below() const { return lo != -std::numeric_limits<double>::infinity(); }
  bool bounded_above() const { return hi != std::numeric_limits<double>::infinity(); }
};

inline Range any_value() { return {}; }
inline Range positive(double hi = std::numeric_limits<double>::infinity()) {
  return {0.0, hi, true, false};
}
inline Range non_negative(double hi = std::numeric_limits<double>::infinity()) {
  return {0.0, hi, false, false};
}
inline Range at_least(double lo, double hi = std::numeric_limits<double>::infinity()) {
  return {lo, hi, false, false};
}
inline Range between(double lo, double hi) { return {lo, hi, false, false}; }
inline Range open_interval(double lo, double hi) { return {lo, hi, true, true}; }
inline Range magnitude(double m) { return {-m, m, false, false}; }

// How a field is read.
enum FieldFlags : unsigned {
  kOptional = 0,
  kRequired = 1u << 0,    // the key must be present
  kOneBased = 1u << 1,    // an index written from 1 in the file, stored from 0
  kIdentifier = 1u << 2,  // a string of [A-Za-z0-9_.-] only (it names files and plots)
};

struct Field {
  const char* key;
  const char* doc;
  Range range = {};  // numbers: the value; lists and strings: the length
  unsigned flags = kOptional;
};

// An enum's spellings: a header defining enum E also defines
//   std::span<const EnumName<E>> enum_names(E);
// found by argument-dependent lookup.
template <class E>
struct EnumName {
  const char* text;
  E value;
};

template <class E>
const char* enum_text(E v) {
  for (const auto& n : enum_names(E{})) {
    if (n.value == v) return n.text;
  }
  return "?";
}

template <class E>
std::optional<E> enum_from_text(std::string_view s) {
  for (const auto& n : enum_names(E{})) {
    if (s == n.text) return n.value;
  }
  return std::nullopt;
}

// "a|b|c": the spellings of an enum, for messages and the reference.
template <class E>
std::string enum_choices() {
  std::string out;
  for (const auto& n : enum_names(E{})) out += (out.empty() ? "" : "|") + std::string(n.text);
  return out;
}

namespace detail {
struct ProbeVisitor {
  template <class... A>
  void operator()(A&&...) {}
  template <class... A>
  void list(A&&...) {}
};
}  // namespace detail

// T is a section: a struct with a field list.
template <class T>
concept Section = requires(T& t, detail::ProbeVisitor& v) {
  T::fields(t, v);
};

// Walks a section's field list with a visitor (const or not).
template <class T, class V>
void visit_fields(T& section, V& v) {
  std::remove_const_t<T>::fields(section, v);
}

}  // namespace og
