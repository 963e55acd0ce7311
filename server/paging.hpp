// Responses cut to a byte budget (the 4 MiB gRPC clients accept by default): the client pages
// on from the last item it got.
#pragma once

#include <google/protobuf/repeated_ptr_field.h>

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

}  // namespace grancyl::server
