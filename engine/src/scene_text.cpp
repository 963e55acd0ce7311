#include "scene_text.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>

#include "grancyl/quoted_text.hpp"
#include "grancyl/scene_file.hpp"

namespace grancyl::detail::scene_text {

// Shortest decimal text that reads back as the same double ("0.7", "1e-05", "inf").
std::string format_number(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char buf[64];
  const auto result = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, result.ptr);
}

// Derived quantities in messages: six significant digits are plenty to read.
std::string format_approx(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

// As format_number, but always a TOML float ("30.0", not the integer "30").
std::string format_toml_float(double v) {
  std::string s = format_number(v);
  if (std::isfinite(v) && s.find_first_of(".e") == std::string::npos) s += ".0";
  return s;
}

std::string format_vec3(const std::array<double, 3>& a) {
  // Appended piece by piece: GCC 12 warns falsely (-Wrestrict) on the chain of operator+.
  std::string out = "[";
  for (int k = 0; k < 3; ++k) {
    if (k) out += ", ";
    out += format_toml_float(a[k]);
  }
  return out + "]";
}

// A TOML basic string: quotes, backslashes and control characters escaped.
std::string quote(std::string_view s) {
  return quoted_text(s);
}

[[noreturn]] void reject(const std::string& key, std::string_view shown, std::string_view reason) {
  throw SceneError(key, key + " = " + std::string(shown) + ": " + std::string(reason));
}

// For rules about a key's presence rather than its value.
[[noreturn]] void reject_key(const std::string& key, std::string_view reason) {
  throw SceneError(key, key + ": " + std::string(reason));
}

void check_int(const std::string& key, std::int64_t v, std::int64_t lo, std::int64_t hi,
               std::string_view why) {
  if (v < lo || v > hi) {
    std::string reason = "allowed range [" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
    if (!why.empty()) reason += " (" + std::string(why) + ")";
    reject(key, std::to_string(v), reason);
  }
}

}  // namespace grancyl::detail::scene_text
