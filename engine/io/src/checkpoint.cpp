#include "grancyl/io/checkpoint.hpp"

#include <array>
#include <cmath>
#include <span>
#include <vector>

#include "durable_write.hpp"
#include "fnv1a.hpp"
#include "grancyl/io/build_info.hpp"
#include "h5_file.hpp"

namespace grancyl::io {

namespace {

using detail::DatasetOptions;
using detail::H5File;
using detail::Open;

constexpr const char* kFormatName = "grancyl-checkpoint";

struct DoubleArray {
  const char* name;
  std::vector<double> Particles::*member;
};
// Every double array of Particles, in the order documented in docs/checkpoint.md.
constexpr std::array<DoubleArray, 21> kParticleDoubles{{
    {"x", &Particles::x},
    {"y", &Particles::y},
    {"z", &Particles::z},
    {"vx", &Particles::vx},
    {"vy", &Particles::vy},
    {"vz", &Particles::vz},
    {"wx", &Particles::wx},
    {"wy", &Particles::wy},
    {"wz", &Particles::wz},
    {"fx", &Particles::fx},
    {"fy", &Particles::fy},
    {"fz", &Particles::fz},
    {"tx", &Particles::tx},
    {"ty", &Particles::ty},
    {"tz", &Particles::tz},
    {"diameter", &Particles::diameter},
    {"inv_mass", &Particles::inv_mass},
    {"inv_inertia", &Particles::inv_inertia},
    {"uwx", &Particles::uwx},
    {"uwy", &Particles::uwy},
    {"uwz", &Particles::uwz},
}};

// Chunked so that every chunk carries a Fletcher-32 checksum: a flipped bit is a read error,
// not a silently different restart.
const DatasetOptions kArray{.chunk_elements = 1u << 16, .deflate = 0, .checksum = true};

template <class T>
void put(H5File& f, const std::string& name, const std::vector<T>& v) {
  f.write<T>(name, std::span<const T>(v), {v.size()}, kArray);
}

void check_sizes(const std::filesystem::path& file, const SimulationState& s) {
  const std::size_t n = s.particles.size();
  const Particles& p = s.particles;
  auto bad = [&](const char* what) {
    throw WriteError(file, std::string("state is inconsistent: ") + what +
                               " does not have one entry per particle");
  };
  for (const auto& a : kParticleDoubles) {
    if ((p.*a.member).size() != n) bad(a.name);
  }
  if (p.species.size() != n) bad("species");
  if (p.id.size() != n) bad("id");
  if (s.ref_x.size() != s.ref_y.size() || s.ref_x.size() != s.ref_z.size()) bad("ref_x/y/z");
}

// A scalar dataset cannot be chunked, so HDF5 gives the step, the time, Omega, the phase, the
// wall angle, the growth and the sample count no Fletcher-32 checksum as it does the arrays;
// the physics text neither. Their digest, an attribute checked at every open, makes a flipped
// bit in them a read error too, not a restart at another phase or Omega.
constexpr const char* kScalarDigest = "scalars_fnv1a";

std::string scalar_digest(const H5File& f) {
  detail::Fnv1a h;
  // Optional values (absent in older files) mix a presence byte; a missing required one is
  // the FileFormatError read_scalar gives, naming it.
  const auto value = [&](const char* name, auto zero, bool optional) {
    const unsigned char present = !optional || f.has(name) ? 1 : 0;
    h.mix(&present, 1);
    if (!present) return;
    const auto v = f.read_scalar<decltype(zero)>(name, true);
    h.mix(&v, sizeof v);
  };
  value("/run/samples_taken", std::int64_t{0}, true);
  value("/state/step", std::int64_t{0}, false);
  for (const char* name : {"/state/time", "/state/omega", "/state/phase", "/state/grow"})
    value(name, 0.0, false);
  value("/state/wall_angle", 0.0, true);
  // The physics text (small: a particle list enters it as its own digest), not /scene/toml,
  // which holds a whole [[particles]] list and is not what a restart reads.
  const std::string physics = f.read_string("/scene/physics");
  const std::uint64_t n = physics.size();
  h.mix(&n, sizeof n);
  h.mix(physics.data(), physics.size());
  return h.hex();
}

void write_file(H5File& f, const SimulationState& s, const Scene& scene,
                std::string_view scene_toml, std::optional<std::int64_t> samples_taken) {
  const int version = kCheckpointFormatVersion;
  f.write_string_attribute("/", "format", {kFormatName}, true);
  f.write_attribute<int>("/", "format_version", std::span<const int>(&version, 1), true);
  f.write_string_attribute("/", "build_id", {std::string(build_id())}, true);
  f.write_string_attribute("/", "created", {utc_now()}, true);

  f.write_string("/scene/toml", std::string(scene_toml));
  f.write_string("/scene/physics", fields_to_text(physics_fields(scene)));

  // The run driver's own count (optional: files from before it, and other writers, lack it).
  if (samples_taken) f.write_scalar<std::int64_t>("/run/samples_taken", *samples_taken);
  f.write_scalar<std::int64_t>("/state/step", s.step);
  f.write_scalar<double>("/state/time", s.time);
  f.write_scalar<double>("/state/omega", s.omega);
  f.write_scalar<double>("/state/phase", s.phase);
  f.write_scalar<double>("/state/wall_angle", s.wall_angle);
  f.write_scalar<double>("/state/grow", s.grow);

  const Particles& p = s.particles;
  for (const auto& a : kParticleDoubles) {
    put(f, std::string("/particles/") + a.name, p.*a.member);
  }
  put(f, "/particles/species", p.species);
  put(f, "/particles/id", p.id);

  put(f, "/neighbour/ref_x", s.ref_x);
  put(f, "/neighbour/ref_y", s.ref_y);
  put(f, "/neighbour/ref_z", s.ref_z);

  const std::size_t c = s.contacts.size();
  std::vector<std::uint32_t> id_i(c), id_j(c);
  std::vector<double> u(3 * c);
  for (std::size_t k = 0; k < c; ++k) {
    id_i[k] = s.contacts[k].id_i;
    id_j[k] = s.contacts[k].id_j;
    u[3 * k] = s.contacts[k].ux;
    u[3 * k + 1] = s.contacts[k].uy;
    u[3 * k + 2] = s.contacts[k].uz;
  }
  put(f, "/contacts/id_i", id_i);
  put(f, "/contacts/id_j", id_j);
  f.write<double>("/contacts/u", std::span<const double>(u), {c, 3}, kArray);

  const std::size_t cw = s.wall_contacts.size();
  std::vector<std::uint32_t> w_id(cw), w_site(cw);
  std::vector<double> w_u(3 * cw);
  for (std::size_t k = 0; k < cw; ++k) {
    const auto& r = s.wall_contacts[k];
    w_id[k] = r.id;
    w_site[k] = r.site;
    w_u[3 * k] = r.ux;
    w_u[3 * k + 1] = r.uy;
    w_u[3 * k + 2] = r.uz;
  }
  put(f, "/wall_contacts/id", w_id);
  put(f, "/wall_contacts/site", w_site);
  f.write<double>("/wall_contacts/u", std::span<const double>(w_u), {cw, 3}, kArray);
  // Of the values as HDF5 holds them, read back through the reader's own path.
  f.write_string_attribute("/", kScalarDigest, {scalar_digest(f)}, true);
}

H5File open_checkpoint(const std::filesystem::path& file) {
  H5File f = H5File::open(file, Open::kRead);
  if (!f.has_attribute("/", "format") || f.read_string_attribute1("/", "format") != kFormatName) {
    f.fail_format("/", "not a grancyl checkpoint (no format = \"grancyl-checkpoint\" attribute)");
  }
  // Files written before the digest have none: they read as before. Another format version
  // may be laid out otherwise: its readers report the version first.
  const auto version = f.has_attribute("/", "format_version")
                           ? f.read_attribute<int>("/", "format_version")
                           : std::vector<int>{};
  if (version.size() == 1 && version[0] == kCheckpointFormatVersion &&
      f.has_attribute("/", kScalarDigest) &&
      f.read_string_attribute1("/", kScalarDigest) != scalar_digest(f))
    f.fail_format("/@" + std::string(kScalarDigest),
                  "the step, time, Omega, phase, wall angle, growth, sample count or physics "
                  "settings differ from their stored digest (the file is damaged)");
  return f;
}

int stored_version(const H5File& f) {
  const auto v = f.read_attribute<int>("/", "format_version");
  if (v.size() != 1) f.fail_format("/@format_version", "expected one integer");
  return v[0];
}

SimulationState read_state(const H5File& f) {
  SimulationState s;
  s.step = f.read_scalar<std::int64_t>("/state/step", true);
  s.time = f.read_scalar<double>("/state/time", true);
  s.omega = f.read_scalar<double>("/state/omega", true);
  s.phase = f.read_scalar<double>("/state/phase", true);
  // Files from before wall_angle was stored: the wall turned one way, as phase measures it.
  s.wall_angle = f.has("/state/wall_angle") ? f.read_scalar<double>("/state/wall_angle", true)
                                            : std::copysign(s.phase, s.omega);
  s.grow = f.read_scalar<double>("/state/grow", true);

  Particles& p = s.particles;
  const auto n = static_cast<std::int64_t>(f.read_1d<double>("/particles/x", -1, true).size());
  for (const auto& a : kParticleDoubles) {
    p.*a.member = f.read_1d<double>(std::string("/particles/") + a.name, n, true);
  }
  p.species = f.read_1d<std::uint8_t>("/particles/species", n, true);
  p.id = f.read_1d<std::uint32_t>("/particles/id", n, true);
  for (std::uint8_t c : p.species) {
    if (c >= kNumSpecies)
      f.fail_format("/particles/species", "species " + std::to_string(c) + " out of range");
  }
  std::vector<bool> seen(static_cast<std::size_t>(n), false);
  for (std::uint32_t id : p.id) {
    if (id >= static_cast<std::uint64_t>(n) || seen[id]) {
      f.fail_format("/particles/id",
                    "ids are not a permutation of 0..N-1 (id " + std::to_string(id) + ")");
    }
    seen[id] = true;
  }

  s.ref_x = f.read_1d<double>("/neighbour/ref_x", -1, true);
  const auto m = static_cast<std::int64_t>(s.ref_x.size());
  if (m != 0 && m != n)
    f.fail_format("/neighbour/ref_x",
                  "length " + std::to_string(m) + ", expected " + std::to_string(n) + " or 0");
  s.ref_y = f.read_1d<double>("/neighbour/ref_y", m, true);
  s.ref_z = f.read_1d<double>("/neighbour/ref_z", m, true);

  const auto id_i = f.read_1d<std::uint32_t>("/contacts/id_i", -1, true);
  const auto c = static_cast<std::int64_t>(id_i.size());
  const auto id_j = f.read_1d<std::uint32_t>("/contacts/id_j", c, true);
  detail::Shape us = f.shape("/contacts/u");
  if (us != detail::Shape{static_cast<hsize_t>(c), 3}) {
    f.fail_format("/contacts/u",
                  "shape " + detail::shape_text(us) + ", expected [" + std::to_string(c) + ", 3]");
  }
  const auto u = f.read<double>("/contacts/u", &us, true);
  if (us != detail::Shape{static_cast<hsize_t>(c), 3}) {
    f.fail_format("/contacts/u",
                  "shape " + detail::shape_text(us) + ", expected [" + std::to_string(c) + ", 3]");
  }
  s.contacts.resize(static_cast<std::size_t>(c));
  for (std::size_t k = 0; k < s.contacts.size(); ++k) {
    if (id_i[k] >= static_cast<std::uint64_t>(n) || id_j[k] >= static_cast<std::uint64_t>(n)) {
      f.fail_format("/contacts/id_i",
                    "contact " + std::to_string(k) + " names a particle beyond N");
    }
    s.contacts[k] = {id_i[k], id_j[k], u[3 * k], u[3 * k + 1], u[3 * k + 2]};
  }

  if (f.has("/wall_contacts/id")) {  // absent in files from before lattice walls
    const auto w_id = f.read_1d<std::uint32_t>("/wall_contacts/id", -1, true);
    const auto cw = static_cast<std::int64_t>(w_id.size());
    const auto w_site = f.read_1d<std::uint32_t>("/wall_contacts/site", cw, true);
    detail::Shape ws{static_cast<hsize_t>(cw), 3};
    const auto w_u = f.read<double>("/wall_contacts/u", &ws, true);
    if (ws != detail::Shape{static_cast<hsize_t>(cw), 3})
      f.fail_format("/wall_contacts/u", "shape " + detail::shape_text(ws) + ", expected [" +
                                            std::to_string(cw) + ", 3]");
    s.wall_contacts.resize(static_cast<std::size_t>(cw));
    for (std::size_t k = 0; k < s.wall_contacts.size(); ++k) {
      if (w_id[k] >= static_cast<std::uint64_t>(n))
        f.fail_format("/wall_contacts/id",
                      "contact " + std::to_string(k) + " names a particle beyond N");
      s.wall_contacts[k] = {w_id[k], w_site[k], w_u[3 * k], w_u[3 * k + 1], w_u[3 * k + 2]};
    }
  }
  return s;
}

}  // namespace

void write_checkpoint(const std::filesystem::path& file, const SimulationState& state,
                      const Scene& scene, std::string_view scene_toml,
                      std::optional<std::int64_t> samples_taken) {
  detail::QuietErrors quiet;
  check_sizes(file, state);
  std::filesystem::path tmp = file;
  tmp += ".tmp";
  std::error_code ec;
  try {
    // Built in memory and written out by us: a full disk is then an ordinary failed write(),
    // never an HDF5 file that cannot be closed.
    std::vector<char> bytes;
    {
      H5File f = H5File::create(file, detail::Create::kInMemory);
      write_file(f, state, scene, scene_toml, samples_taken);
      bytes = f.image();
      f.close();
    }
    detail::write_bytes(tmp, bytes);
    detail::durable_rename(tmp, file);
  } catch (const WriteError& e) {
    std::filesystem::remove(tmp, ec);
    throw WriteError(file, e.what());
  } catch (...) {
    std::filesystem::remove(tmp, ec);
    throw;
  }
}

CheckpointInfo read_checkpoint_info(const std::filesystem::path& file) {
  detail::QuietErrors quiet;
  H5File f = open_checkpoint(file);
  CheckpointInfo info;
  info.format_version = stored_version(f);
  if (info.format_version != kCheckpointFormatVersion) return info;  // layout may differ
  info.build_id = f.read_string_attribute1("/", "build_id");
  info.created = f.read_string_attribute1("/", "created");
  info.scene_toml = f.read_string("/scene/toml");
  info.physics = fields_from_text(f.read_string("/scene/physics"));
  info.step = f.read_scalar<std::int64_t>("/state/step", true);
  info.time = f.read_scalar<double>("/state/time", true);
  info.omega = f.read_scalar<double>("/state/omega", true);
  info.phase = f.read_scalar<double>("/state/phase", true);
  info.grow = f.read_scalar<double>("/state/grow", true);
  if (f.has("/run/samples_taken"))
    info.samples_taken = f.read_scalar<std::int64_t>("/run/samples_taken", true);
  auto length = [&](const char* name) {
    const detail::Shape s = f.shape(name);
    if (s.size() != 1) f.fail_format(name, "shape " + detail::shape_text(s) + ", expected [n]");
    return s[0];
  };
  info.particles = length("/particles/x");
  info.contacts = length("/contacts/id_i");
  return info;
}

SimulationState read_checkpoint(const std::filesystem::path& file, const Scene& expected) {
  detail::QuietErrors quiet;
  H5File f = open_checkpoint(file);
  const int version = stored_version(f);
  if (version != kCheckpointFormatVersion) {
    throw CheckpointMismatch(file, "format_version", std::to_string(version),
                             std::to_string(kCheckpointFormatVersion));
  }
  // Omega may change across a restart: a steered run's checkpoint holds the Omega it turned
  // at (/state/omega); the RunDriver applies the scene's over it as a steer.
  const auto compared = [](std::vector<SceneField> v) {
    std::erase_if(v, [](const SceneField& x) { return x.key == "drum.omega"; });
    return v;
  };
  FieldDifference diff;
  if (first_difference(compared(fields_from_text(f.read_string("/scene/physics"))),
                       compared(physics_fields(expected)), diff)) {
    throw CheckpointMismatch(file, diff.key, diff.left, diff.right);
  }
  return read_state(f);
}

bool is_checkpoint_file(const std::filesystem::path& file) {
  detail::QuietErrors quiet;
  try {
    const H5File f = H5File::open(file, Open::kRead);
    return f.has_attribute("/", "format") && f.read_string_attribute1("/", "format") == kFormatName;
  } catch (const FileFormatError&) {
    return false;
  }
}

SimulationState read_checkpoint_unchecked(const std::filesystem::path& file) {
  detail::QuietErrors quiet;
  H5File f = open_checkpoint(file);
  const int version = stored_version(f);
  if (version != kCheckpointFormatVersion) {
    throw CheckpointMismatch(file, "format_version", std::to_string(version),
                             std::to_string(kCheckpointFormatVersion));
  }
  return read_state(f);
}

std::string read_checkpoint_scene_toml(const std::filesystem::path& file) {
  detail::QuietErrors quiet;
  return open_checkpoint(file).read_string("/scene/toml");
}

}  // namespace grancyl::io
