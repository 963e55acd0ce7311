#include <algorithm>
#include <charconv>
#include <cmath>
#include <stdexcept>

#include "grancyl/io/h5md.hpp"

namespace grancyl::io {

namespace {

// SplitMix64 finaliser: a per-id uniform number that does not depend on N or particle order.
double unit_hash(std::uint64_t seed, std::uint32_t id) {
  std::uint64_t z = seed * 0x9E3779B97F4A7C15ull + id + 0x632BE59BD9B4E019ull;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  z ^= z >> 31;
  return static_cast<double>(z >> 11) * 0x1.0p-53;
}

std::string num(double v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

std::uint32_t stride_of(double fraction) {
  if (!(fraction > 0)) throw std::invalid_argument("selection fraction must be > 0");
  return static_cast<std::uint32_t>(std::max(1.0, std::round(1.0 / std::min(fraction, 1.0))));
}

// 1st, 2nd, 3rd, 4th, ..., 11th, 12th, 13th, 21st, ...
std::string ordinal(std::uint64_t k) {
  const char* suffix = "th";
  if (k % 100 < 11 || k % 100 > 13) {
    if (k % 10 == 1) suffix = "st";
    if (k % 10 == 2) suffix = "nd";
    if (k % 10 == 3) suffix = "rd";
  }
  return std::to_string(k) + suffix;
}

}  // namespace

Selection Selection::random_fraction(double fraction, std::uint64_t seed) {
  Selection s;
  s.kind = Kind::kRandomFraction;
  s.fraction = fraction;
  s.seed = seed;
  return s;
}

Selection Selection::strided_fraction(double fraction) {
  Selection s;
  s.kind = Kind::kStridedFraction;
  s.fraction = fraction;
  return s;
}

Selection Selection::of_species(int species) {
  Selection s;
  s.kind = Kind::kSpecies;
  s.species = species;
  return s;
}

Selection Selection::axial_slab(double z0, double z1) {
  Selection s;
  s.kind = Kind::kAxialSlab;
  s.lo = std::min(z0, z1);
  s.hi = std::max(z0, z1);
  return s;
}

Selection Selection::radial_slab(double r0, double r1) {
  Selection s;
  s.kind = Kind::kRadialSlab;
  s.lo = std::min(r0, r1);
  s.hi = std::max(r0, r1);
  return s;
}

Selection Selection::id_list(std::vector<std::uint32_t> ids) {
  Selection s;
  s.kind = Kind::kIds;
  s.ids = std::move(ids);
  return s;
}

std::string Selection::describe() const {
  switch (kind) {
    case Kind::kAll:
      return "all";
    case Kind::kRandomFraction:
      return "random fraction " + num(fraction) + " (seed " + std::to_string(seed) + ")";
    case Kind::kStridedFraction:
      return "strided fraction " + num(fraction) + " (every " +
             (stride_of(fraction) == 1 ? std::string() : ordinal(stride_of(fraction)) + " ") +
             "id)";
    case Kind::kSpecies:
      return "species " + std::to_string(species);
    case Kind::kAxialSlab:
      return "axial slab z in [" + num(lo) + ", " + num(hi) + "] at the first frame";
    case Kind::kRadialSlab:
      return "radial slab r in [" + num(lo) + ", " + num(hi) + "] at the first frame";
    case Kind::kIds:
      return "explicit list of " + std::to_string(ids.size()) + " ids" +
             (note.empty() ? "" : ": " + note);
  }
  return "unknown";
}

std::vector<std::uint32_t> Selection::resolve(const Frame& f) const {
  const std::size_t n = f.id.size();
  std::vector<std::uint32_t> out;
  auto take_if = [&](auto&& pred) {
    for (std::size_t k = 0; k < n; ++k) {
      if (pred(k)) out.push_back(f.id[k]);
    }
  };
  switch (kind) {
    case Kind::kAll:
      out = f.id;
      break;
    case Kind::kRandomFraction:
      take_if([&](std::size_t k) { return unit_hash(seed, f.id[k]) < fraction; });
      break;
    case Kind::kStridedFraction: {
      const std::uint32_t stride = stride_of(fraction);
      take_if([&](std::size_t k) { return f.id[k] % stride == 0; });
      break;
    }
    case Kind::kSpecies:
      if (f.species.size() != n) throw std::invalid_argument("frame has no species");
      take_if([&](std::size_t k) { return f.species[k] == species; });
      break;
    case Kind::kAxialSlab:
      take_if([&](std::size_t k) { return f.z[k] >= lo && f.z[k] <= hi; });
      break;
    case Kind::kRadialSlab:
      take_if([&](std::size_t k) {
        const double r = std::hypot(static_cast<double>(f.x[k]), static_cast<double>(f.y[k]));
        return r >= lo && r <= hi;
      });
      break;
    case Kind::kIds: {
      std::vector<std::uint32_t> present = f.id;
      std::sort(present.begin(), present.end());
      for (std::uint32_t id : ids) {
        if (!std::binary_search(present.begin(), present.end(), id)) {
          throw std::invalid_argument("selection names particle id " + std::to_string(id) +
                                      ", which is not in the frame");
        }
      }
      out = ids;
      break;
    }
  }
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  if (out.empty()) throw std::invalid_argument("snapshot selection '" + describe() + "' is empty");
  return out;
}

}  // namespace grancyl::io
