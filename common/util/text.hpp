// Checks of the strings the programs take from outside (samples, command
// lines), and a safe way to show one in a log line. Each check returns ""
// when the string is fine, else the reason, naming the field and the value.
//   - an identifier (agent id, world id, identity): 1 to `max` characters,
//     printable ASCII without spaces;
//   - free text (a version string, a status reason, an error): at most `max`
//     bytes, no control characters (so a log line stays one line);
//     printable() makes a string this process sends fit that.
#pragma once

#include <cstddef>
#include <cstdio>
#include <string>
#include <string_view>

namespace og {

// `s` for a message: control characters, bytes past ASCII, quotes and
// backslashes escaped (\xNN), at most `max` characters of it shown.
inline std::string shown(std::string_view s, std::size_t max = 80) {
  std::string out = "'";
  std::size_t n = 0;
  for (const char ch : s) {
    if (n++ == max) {
      out += "...";
      break;
    }
    const auto c = static_cast<unsigned char>(ch);
    if (c < 0x20 || c >= 0x7f || c == '\'' || c == '\\') {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\x%02x", c);
      out += buf;
    } else {
      out += ch;
    }
  }
  return out + "'";
}

// Free text: at most `max` bytes, none of them a control character.
inline std::string text_problem(std::string_view field, std::string_view value, std::size_t max) {
  if (value.size() > max) {
    return std::string(field) + " has " + std::to_string(value.size()) + " characters, more than " +
           std::to_string(max) + ": " + shown(value);
  }
  for (const char ch : value) {
    const auto c = static_cast<unsigned char>(ch);
    if (c < 0x20 || c == 0x7f) {
      return std::string(field) + " " + shown(value) + " holds a control character";
    }
  }
  return "";
}

// An identifier: 1 to `max` characters, each printable ASCII other than a space.
inline std::string id_problem(std::string_view field, std::string_view value, std::size_t max) {
  if (value.empty()) return std::string(field) + " is empty";
  if (value.size() > max) {
    return std::string(field) + " has " + std::to_string(value.size()) + " characters, more than " +
           std::to_string(max) + ": " + shown(value);
  }
  for (const char ch : value) {
    const auto c = static_cast<unsigned char>(ch);
    if (c <= 0x20 || c >= 0x7f) {
      return std::string(field) + " " + shown(value) +
             " holds a character other than printable ASCII (no spaces)";
    }
  }
  return "";
}

// `s` made fit for a field that text_problem checks: each control
// character replaced by a space, and cut to at most `max` bytes (ending in
// "..." where it was cut). For text this process sends (a status reason, an
// error), so that no receiver refuses it.
inline std::string printable(std::string_view s, std::size_t max) {
  std::string out(s.substr(0, s.size() <= max ? s.size() : (max >= 3 ? max - 3 : max)));
  for (char& ch : out) {
    const auto c = static_cast<unsigned char>(ch);
    if (c < 0x20 || c == 0x7f) ch = ' ';
  }
  if (s.size() > max && max >= 3) out += "...";
  return out;
}

}  // namespace og
