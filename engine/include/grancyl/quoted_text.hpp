// A string as a double-quoted literal that a TOML basic string and JSON both read back as the
// same text: the quote and backslash escaped, \n \r \t, and the other control characters and
// DEL as \u00XX. Header-only: the scene writer and grancyl-client (its --json output) share it
// without the client linking engine code.
#pragma once

#include <cstdio>
#include <string>
#include <string_view>

namespace grancyl {

inline std::string quoted_text(std::string_view s) {
  std::string out = "\"";
  for (const char ch : s) {
    const auto c = static_cast<unsigned char>(ch);
    switch (c) {
      case '"':
        out += "\\\"";
        break;
      case '\\':
        out += "\\\\";
        break;
      case '\n':
        out += "\\n";
        break;
      case '\r':
        out += "\\r";
        break;
      case '\t':
        out += "\\t";
        break;
      default:
        if (c < 0x20 || c == 0x7f) {
          char buf[8];
          std::snprintf(buf, sizeof buf, "\\u%04x", static_cast<unsigned>(c));
          out += buf;
        } else {
          out += ch;
        }
    }
  }
  return out + "\"";
}

}  // namespace grancyl
