// Every string a program takes on its command line is bounded at parse, by
// one of these validators (for programs that use CLI11): one past its bound
// ends the program before it starts, with a message naming the option, the
// length and the bound ("--world-id: the value has 65 characters, more than
// 64: '...'"), instead of being cut where it is used (a world id cut by the
// IDL's string<64> is another world's id).
#pragma once

#include <CLI/CLI.hpp>
#include <cstddef>
#include <string>

#include "util/text.hpp"

namespace og::cli {

inline constexpr std::size_t kMaxPathChars = 4096;  // a path (PATH_MAX)
inline constexpr std::size_t kMaxTextChars = 1024;  // any other option's value

// An identifier (util/text.hpp id_problem): 1 to `max` printable ASCII
// characters, no spaces.
inline CLI::Validator identifier(std::size_t max) {
  return CLI::Validator([max](std::string& v) { return id_problem("the value", v, max); },
                        "ID of at most " + std::to_string(max) + " characters", "identifier");
}

// Free text (util/text.hpp text_problem): at most `max` bytes, no control characters.
inline CLI::Validator text(std::size_t max = kMaxTextChars) {
  return CLI::Validator([max](std::string& v) { return text_problem("the value", v, max); },
                        "at most " + std::to_string(max) + " characters", "text");
}

// A path: at most kMaxPathChars bytes, no control characters.
inline CLI::Validator path() { return text(kMaxPathChars); }

}  // namespace og::cli
