#include "frame_parts.hpp"

#include <stdexcept>
#include <string>
#include <utility>

namespace grancyl::server {

namespace v1 = grancyl::v1;

namespace {

// Entries [first, last) of a repeated field that has one entry per particle; a field left
// empty (velocities not asked for, the other position encoding) stays empty.
template <class Field>
void slice(const Field& from, int n, int first, int last, Field* to) {
  if (from.size() != n) return;
  to->Add(from.begin() + first, from.begin() + last);
}

// The same for a bytes field with `width` bytes per particle.
void slice_bytes(const std::string& from, int n, int width, int first, int last, std::string* to) {
  if (from.size() != static_cast<std::size_t>(n) * static_cast<std::size_t>(width)) return;
  to->assign(from, static_cast<std::size_t>(first) * width,
             static_cast<std::size_t>(last - first) * width);
}

v1::Frame part_of(const v1::Frame& whole, const v1::Frame& header, int first, int last) {
  const int n = whole.id_size();
  v1::Frame p = header;
  slice(whole.id(), n, first, last, p.mutable_id());
  slice_bytes(whole.species(), n, 1, first, last, p.mutable_species());
  slice(whole.diameter(), n, first, last, p.mutable_diameter());
  slice(whole.x(), n, first, last, p.mutable_x());
  slice(whole.y(), n, first, last, p.mutable_y());
  slice(whole.z(), n, first, last, p.mutable_z());
  slice_bytes(whole.xyz_u16(), n, 6, first, last, p.mutable_xyz_u16());  // x y z as uint16
  slice(whole.vx(), n, first, last, p.mutable_vx());
  slice(whole.vy(), n, first, last, p.mutable_vy());
  slice(whole.vz(), n, first, last, p.mutable_vz());
  return p;
}

// Moves the per-particle fields of `from` into `to`, leaving `from` the header alone.
void take_particles(v1::Frame& from, v1::Frame& to) {
  to.mutable_id()->Swap(from.mutable_id());
  to.mutable_species()->swap(*from.mutable_species());
  to.mutable_diameter()->Swap(from.mutable_diameter());
  to.mutable_x()->Swap(from.mutable_x());
  to.mutable_y()->Swap(from.mutable_y());
  to.mutable_z()->Swap(from.mutable_z());
  to.mutable_xyz_u16()->swap(*from.mutable_xyz_u16());
  to.mutable_vx()->Swap(from.mutable_vx());
  to.mutable_vy()->Swap(from.mutable_vy());
  to.mutable_vz()->Swap(from.mutable_vz());
}

}  // namespace

std::vector<v1::Frame> split_frame(v1::Frame whole, std::size_t max_bytes) {
  std::vector<v1::Frame> parts;
  whole.set_part(0);
  whole.set_parts(1);  // measured with the fields it goes out with
  if (whole.ByteSizeLong() <= max_bytes) {
    parts.push_back(std::move(whole));
    return parts;
  }
  v1::Frame particles;
  take_particles(whole, particles);
  const v1::Frame& header = whole;  // every other field, repeated in each part
  const int n = particles.id_size();
  // Equal runs of particles; one more part whenever one of them is still too large (ids are
  // varints, so runs of equal length differ a little in size).
  const std::size_t body = particles.ByteSizeLong() + header.ByteSizeLong();
  int k = static_cast<int>((body + max_bytes - 1) / max_bytes);
  for (; k <= n; ++k) {
    parts.clear();
    bool fits = true;
    for (int i = 0; i < k && fits; ++i) {
      const int first = static_cast<int>(static_cast<long long>(n) * i / k);
      const int last = static_cast<int>(static_cast<long long>(n) * (i + 1) / k);
      parts.push_back(part_of(particles, header, first, last));
      parts.back().set_part(static_cast<std::uint32_t>(i));
      parts.back().set_parts(static_cast<std::uint32_t>(k));
      fits = parts.back().ByteSizeLong() <= max_bytes;
    }
    if (fits) return parts;
  }
  throw std::length_error("a frame part of one particle is larger than " +
                          std::to_string(max_bytes) + " bytes");
}

}  // namespace grancyl::server
