#include "frame_filter.hpp"

#include <openssl/evp.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <unordered_map>

#include "ids.hpp"

namespace grancyl::server {
namespace {

std::uint64_t mix64(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

constexpr double kColumnWidth = 1.0;  // x width of a free-surface column [MD length]
constexpr double kSliceWidth = 2.0;   // z width of a free-surface column [MD length]

}  // namespace

bool keep_by_fraction(std::uint32_t id, double fraction) {
  if (!(fraction > 0) || fraction >= 1) return true;
  const double u = static_cast<double>(mix64(id) >> 11) * 0x1.0p-53;  // uniform in [0, 1)
  return u < fraction;
}

std::vector<bool> visible_particles(const Frame& f, const DrumShape& drum) {
  const std::size_t n = f.x.size();
  std::vector<bool> vis(n, false);
  if (n == 0) return vis;
  double r_wall = 0;
  double z_lo = std::numeric_limits<double>::max(), z_hi = std::numeric_limits<double>::lowest();
  double x_lo = std::numeric_limits<double>::max();
  for (std::size_t i = 0; i < n; ++i) {
    const double r = std::hypot(double{f.x[i]}, double{f.y[i]}) + 0.5 * f.diameter[i];
    r_wall = std::max(r_wall, r);
    z_lo = std::min(z_lo, double{f.z[i]} - 0.5 * f.diameter[i]);
    z_hi = std::max(z_hi, double{f.z[i]} + 0.5 * f.diameter[i]);
    x_lo = std::min(x_lo, double{f.x[i]});
  }
  // Height map of the bed: the highest particle top in each (x column, z slice).
  auto cell_of = [&](std::size_t i) {
    const auto cx = static_cast<std::int64_t>(std::floor((f.x[i] - x_lo) / kColumnWidth));
    const auto cz = static_cast<std::int64_t>(std::floor((f.z[i] - z_lo) / kSliceWidth));
    return (cx << 32) ^ cz;
  };
  std::unordered_map<std::int64_t, double> top;
  top.reserve(n / 4 + 1);
  for (std::size_t i = 0; i < n; ++i) {
    const double t = f.y[i] + 0.5 * f.diameter[i];
    auto [it, fresh] = top.try_emplace(cell_of(i), t);
    if (!fresh) it->second = std::max(it->second, t);
  }
  for (std::size_t i = 0; i < n; ++i) {
    const double d = f.diameter[i];
    const double r = std::hypot(double{f.x[i]}, double{f.y[i]}) + 0.5 * d;
    const bool at_wall = r >= r_wall - d;
    const bool at_surface = f.y[i] + 0.5 * d >= top[cell_of(i)] - d;
    const bool at_cap =
        !drum.periodic && (f.z[i] - 0.5 * d <= z_lo + d || f.z[i] + 0.5 * d >= z_hi - d);
    vis[i] = at_wall || at_surface || at_cap;
  }
  return vis;
}

std::vector<std::uint32_t> select_particles(const Frame& f, const FrameSelection& sel,
                                            const DrumShape& drum) {
  const std::size_t n = f.x.size();
  std::vector<bool> vis;
  if (sel.visible_only) vis = visible_particles(f, drum);
  std::vector<std::uint32_t> ids = sel.ids;
  std::sort(ids.begin(), ids.end());
  std::vector<std::uint32_t> out;
  out.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    if (!ids.empty() && !std::binary_search(ids.begin(), ids.end(), f.id[i])) continue;
    if (!sel.species.empty() &&
        std::find(sel.species.begin(), sel.species.end(), f.species[i]) == sel.species.end())
      continue;
    if (sel.slab && (f.z[i] < sel.slab->first || f.z[i] > sel.slab->second)) continue;
    if (!keep_by_fraction(f.id[i], sel.fraction)) continue;
    if (sel.visible_only && !vis[i]) continue;
    out.push_back(static_cast<std::uint32_t>(i));
  }
  return out;
}

QuantisedPositions quantise_positions(const Frame& f, const std::vector<std::uint32_t>& idx) {
  QuantisedPositions q;
  q.xyz.resize(idx.size() * 3);
  if (idx.empty()) return q;
  const std::vector<float>* axes[3] = {&f.x, &f.y, &f.z};
  for (int a = 0; a < 3; ++a) {
    const std::vector<float>& v = *axes[a];
    double lo = std::numeric_limits<double>::max(), hi = std::numeric_limits<double>::lowest();
    for (std::uint32_t i : idx) {
      lo = std::min(lo, double{v[i]});
      hi = std::max(hi, double{v[i]});
    }
    q.origin[a] = lo;
    q.scale[a] = hi > lo ? (hi - lo) / 65535.0 : 1.0;
    for (std::size_t k = 0; k < idx.size(); ++k) {
      const double t = std::round((v[idx[k]] - lo) / q.scale[a]);
      q.xyz[3 * k + static_cast<std::size_t>(a)] =
          static_cast<std::uint16_t>(std::clamp(t, 0.0, 65535.0));
    }
  }
  return q;
}

std::string frame_digest(const Frame& f) {
  std::vector<std::uint32_t> order(f.id.size());
  std::iota(order.begin(), order.end(), 0u);
  std::sort(order.begin(), order.end(), [&](auto a, auto b) { return f.id[a] < f.id[b]; });
  std::string buf;
  buf.reserve(8 + order.size() * 33);
  auto put = [&](const void* p, std::size_t n) { buf.append(static_cast<const char*>(p), n); };
  put(&f.step, sizeof f.step);
  for (std::uint32_t i : order) {
    put(&f.id[i], 4);
    for (const std::vector<float>* v : {&f.x, &f.y, &f.z, &f.vx, &f.vy, &f.vz, &f.diameter}) {
      const float x = i < v->size() ? (*v)[i] : 0.0f;
      put(&x, 4);
    }
    const std::uint8_t s = i < f.species.size() ? f.species[i] : 0;
    put(&s, 1);
  }
  unsigned char md[EVP_MAX_MD_SIZE];
  unsigned int len = 0;
  if (EVP_Digest(buf.data(), buf.size(), md, &len, EVP_sha256(), nullptr) != 1)
    throw std::runtime_error("SHA-256 failed");
  return to_hex(std::string_view(reinterpret_cast<const char*>(md), len));
}

}  // namespace grancyl::server
