// FNV-1a, 64 bits: a digest of exact bytes for the checks that bits did not change (a stored
// particle list, a checkpoint's scalars). Not cryptographic; it catches damage, not intent.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

namespace grancyl::io::detail {

class Fnv1a {
 public:
  void mix(const void* data, std::size_t n) {
    const auto* b = static_cast<const unsigned char*>(data);
    for (std::size_t i = 0; i < n; ++i) h_ = (h_ ^ b[i]) * 1099511628211ull;
  }
  std::uint64_t value() const { return h_; }
  std::string hex() const;  // 16 lower-case hex digits

 private:
  std::uint64_t h_ = 1469598103934665603ull;
};

inline std::string Fnv1a::hex() const {
  static constexpr char kDigits[] = "0123456789abcdef";
  std::string s(16, '0');
  for (int i = 0; i < 16; ++i) s[15 - i] = kDigits[(h_ >> (4 * i)) & 0xf];
  return s;
}

}  // namespace grancyl::io::detail
