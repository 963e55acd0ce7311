#include "ids.hpp"

#include <random>

namespace grancyl::server {

std::optional<std::string> check_run_id(std::string_view id) {
  if (id.empty()) return "run id is empty";
  if (id.size() > 64) return "run id is longer than 64 characters";
  for (char c : id) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '-';
    if (!ok) return "run id may only contain a-z, 0-9 and '-'";
  }
  return std::nullopt;
}

std::optional<std::string> check_artifact_name(std::string_view name) {
  if (name.empty()) return "artifact name is empty";
  if (name.size() > 512) return "artifact name is longer than 512 characters";
  if (name.front() == '/') return "artifact name must be relative to the run directory";
  std::size_t start = 0;
  while (start <= name.size()) {
    std::size_t end = name.find('/', start);
    if (end == std::string_view::npos) end = name.size();
    const std::string_view part = name.substr(start, end - start);
    if (part.empty()) return "artifact name has an empty path component";
    if (part == "." || part == "..") return "artifact name may not contain '.' or '..' components";
    for (char c : part) {
      const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                      c == '.' || c == '_' || c == '-';
      if (!ok) return "artifact name may only contain A-Z, a-z, 0-9, '.', '_', '-' and '/'";
    }
    start = end + 1;
  }
  return std::nullopt;
}

std::string make_run_id(std::string_view scene_name) {
  std::string base;
  for (char c : scene_name) {
    if (base.size() >= 40) break;
    if (c >= 'A' && c <= 'Z') c = static_cast<char>(c - 'A' + 'a');
    const bool ok = (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9');
    if (ok)
      base += c;
    else if (!base.empty() && base.back() != '-')
      base += '-';
  }
  while (!base.empty() && base.back() == '-') base.pop_back();
  if (base.empty()) base = "run";
  std::random_device rd;
  const std::uint32_t r = rd();
  static constexpr char kHex[] = "0123456789abcdef";
  base += '-';
  for (int shift = 28; shift >= 0; shift -= 4) base += kHex[(r >> shift) & 0xf];
  return base;
}

std::string to_hex(std::string_view bytes) {
  static constexpr char kHex[] = "0123456789abcdef";
  std::string out;
  out.reserve(bytes.size() * 2);
  for (unsigned char c : bytes) {
    out += kHex[c >> 4];
    out += kHex[c & 0xf];
  }
  return out;
}

}  // namespace grancyl::server
