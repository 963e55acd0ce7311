// Responses cut to a byte budget (the 4 MiB gRPC clients accept by default): the client pages
// on from the last item it got.
#pragma once

#include <google/protobuf/repeated_ptr_field.h>

#include <algorithm>
#include <cstdint>

namespace grancyl::server {

// Appends convert(item) for each item to `out` while the response stays within `budget`
// bytes, `used` of which are taken already; always at least one item. True if items were
// left out.
template <class Msg, class Items, class Convert>
bool fill_page(google::protobuf::RepeatedPtrField<Msg>& out, const Items& items, Convert convert,
               std::int64_t used, std::int64_t budget) {
  for (const auto& item : items) {
    Msg msg;
    convert(item, &msg);
    const auto size = static_cast<std::int64_t>(msg.ByteSizeLong()) + 6;  // tag and length
    if (!out.empty() && used + size > budget) return true;
    used += size;
    *out.Add() = std::move(msg);
  }
  return false;
}

// Items read from the registry for one page: what the client asked for (0: no limit), but
// never more than kPageRead, so that paging through a long log reads each item once.
inline constexpr std::int64_t kPageRead = 10'000;
inline std::int64_t bounded_read(std::int64_t asked) {
  return asked > 0 ? std::min(asked, kPageRead) : kPageRead;
}
// Whether a read of `got` items stopped at kPageRead while the client wanted more.
inline bool more_than_read(std::size_t got, std::int64_t asked) {
  return static_cast<std::int64_t>(got) == kPageRead && (asked == 0 || asked > kPageRead);
}

}  // namespace grancyl::server
