#include "json_text.hpp"

#include "grancyl/quoted_text.hpp"

namespace grancyl::client {

std::string json_string(std::string_view s) {
  return quoted_text(s);
}

}  // namespace grancyl::client
