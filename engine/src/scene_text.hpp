// How scene values are written in scene files and error messages, and how a bad value is
// refused (SceneError naming the key): shared by the reader (scene_file.cpp), the checks
// (scene_validation.cpp) and the writer (scene_writer.cpp).
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <string_view>

namespace grancyl::detail::scene_text {

// Shortest decimal text that reads back as the same double ("0.7", "1e-05", "inf").
std::string format_number(double v);

// Derived quantities in messages: six significant digits are plenty to read.
std::string format_approx(double v);

// As format_number, but always a TOML float ("30.0", not the integer "30").
std::string format_toml_float(double v);

// A TOML array of three floats.
std::string format_vec3(const std::array<double, 3>& a);

// A TOML basic string: quotes, backslashes and control characters escaped.
std::string quote(std::string_view s);

[[noreturn]] void reject(const std::string& key, std::string_view shown, std::string_view reason);

// For rules about a key's presence rather than its value.
[[noreturn]] void reject_key(const std::string& key, std::string_view reason);

// v in [lo, hi], else refused with the range; `why` explains a bound derived from other settings.
void check_int(const std::string& key, std::int64_t v, std::int64_t lo, std::int64_t hi,
               std::string_view why = {});

}  // namespace grancyl::detail::scene_text
