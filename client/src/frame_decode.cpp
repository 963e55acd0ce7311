#include "frame_decode.hpp"

#include <string>
#include <utility>

#include "exit_codes.hpp"

namespace grancyl::client {

namespace {

void require(bool ok, const std::string& what) {
  if (!ok) throw ClientError(ExitCode::kServer, "malformed frame from the server: " + what);
}

std::uint16_t u16_at(const std::string& bytes, std::size_t i) {
  return static_cast<std::uint16_t>(static_cast<unsigned char>(bytes[2 * i]) |
                                    (static_cast<unsigned char>(bytes[2 * i + 1]) << 8));
}

}  // namespace

void append_frame_part(grancyl::v1::Frame& whole, const grancyl::v1::Frame& part) {
  require(part.step() == whole.step() && part.parts() == whole.parts() &&
              part.part() == whole.part() + 1 && part.part() < part.parts() &&
              part.encoding() == whole.encoding(),
          "part " + std::to_string(part.part()) + " of " + std::to_string(part.parts()) +
              " at step " + std::to_string(part.step()) + " does not follow part " +
              std::to_string(whole.part()) + " at step " + std::to_string(whole.step()));
  whole.set_part(part.part());
  whole.mutable_id()->Add(part.id().begin(), part.id().end());
  whole.mutable_species()->append(part.species());
  whole.mutable_xyz_u16()->append(part.xyz_u16());
  for (auto [to, from] : {std::pair{whole.mutable_diameter(), &part.diameter()},
                          {whole.mutable_x(), &part.x()},
                          {whole.mutable_y(), &part.y()},
                          {whole.mutable_z(), &part.z()},
                          {whole.mutable_vx(), &part.vx()},
                          {whole.mutable_vy(), &part.vy()},
                          {whole.mutable_vz(), &part.vz()}})
    to->Add(from->begin(), from->end());
}

bool read_whole_frame(grpc::ClientReaderInterface<grancyl::v1::Frame>& reader,
                      grancyl::v1::Frame* whole) {
  if (!reader.Read(whole)) return false;
  require(whole->part() == 0, "a frame began with part " + std::to_string(whole->part()));
  grancyl::v1::Frame part;
  while (whole->part() + 1 < whole->parts()) {
    if (!reader.Read(&part)) return false;  // cut off (cancelled, or the server went away)
    append_frame_part(*whole, part);
  }
  whole->set_part(0);
  whole->set_parts(1);
  return true;
}

DecodedFrame decode_frame(const grancyl::v1::Frame& w) {
  DecodedFrame d;
  d.drum_diameter = w.drum_diameter();
  d.drum_length = w.drum_length();
  d.total_particles = w.total_particles();
  Frame& f = d.frame;
  f.step = w.step();
  f.time = w.time();
  f.revolutions = w.revolutions();
  const std::size_t n = static_cast<std::size_t>(w.id_size());
  f.id.assign(w.id().begin(), w.id().end());
  require(w.species().size() == n, "species count differs from id count");
  f.species.assign(w.species().begin(), w.species().end());
  require(static_cast<std::size_t>(w.diameter_size()) == n, "diameter count differs");
  f.diameter.assign(w.diameter().begin(), w.diameter().end());
  if (w.encoding() == grancyl::v1::POSITION_ENCODING_UINT16) {
    require(w.xyz_u16().size() == 6 * n, "xyz_u16 is not 3 x 2 bytes per particle");
    const auto& o = w.quant_origin();
    const auto& s = w.quant_scale();
    f.x.resize(n), f.y.resize(n), f.z.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      f.x[i] = static_cast<float>(o.x() + u16_at(w.xyz_u16(), 3 * i) * s.x());
      f.y[i] = static_cast<float>(o.y() + u16_at(w.xyz_u16(), 3 * i + 1) * s.y());
      f.z[i] = static_cast<float>(o.z() + u16_at(w.xyz_u16(), 3 * i + 2) * s.z());
    }
  } else {
    require(static_cast<std::size_t>(w.x_size()) == n &&
                static_cast<std::size_t>(w.y_size()) == n &&
                static_cast<std::size_t>(w.z_size()) == n,
            "position count differs from id count");
    f.x.assign(w.x().begin(), w.x().end());
    f.y.assign(w.y().begin(), w.y().end());
    f.z.assign(w.z().begin(), w.z().end());
  }
  if (w.vx_size() > 0) {
    require(static_cast<std::size_t>(w.vx_size()) == n &&
                static_cast<std::size_t>(w.vy_size()) == n &&
                static_cast<std::size_t>(w.vz_size()) == n,
            "velocity count differs from id count");
    f.vx.assign(w.vx().begin(), w.vx().end());
    f.vy.assign(w.vy().begin(), w.vy().end());
    f.vz.assign(w.vz().begin(), w.vz().end());
  }
  return d;
}

SurfaceProfile surface_profile_of(const DecodedFrame& d) {
  const Frame& f = d.frame;
  const std::vector<double> x(f.x.begin(), f.x.end()), y(f.y.begin(), f.y.end()),
      z(f.z.begin(), f.z.end()), diameter(f.diameter.begin(), f.diameter.end());
  ConfigView view;
  view.x = x;
  view.y = y;
  view.z = z;
  view.diameter = diameter;
  view.species = f.species;
  view.drum_diameter = d.drum_diameter;
  view.drum_length = d.drum_length;
  return surface_profile(view);
}

}  // namespace grancyl::client
