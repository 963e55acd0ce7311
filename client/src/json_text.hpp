// Tiny helpers for the few JSON objects the client writes itself (not protobuf messages).
#pragma once

#include <string>
#include <string_view>

namespace grancyl::client {

// `s` as a JSON string literal, quotes included.
std::string json_string(std::string_view s);

}  // namespace grancyl::client
