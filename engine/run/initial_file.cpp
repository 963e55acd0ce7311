#include "grancyl/run/initial_file.hpp"

#include <stdexcept>

#include "grancyl/io/checkpoint.hpp"
#include "grancyl/io/h5md.hpp"
#include "grancyl/scene_file.hpp"

namespace grancyl {

namespace {

// The file's grains must fit this scene's drum as a [[particles]] list must (inside the wall
// and the caps, no pair overlapping into a blow-up): a file from a larger drum otherwise failed
// at step 0 as "left the drum", with a hint about dt.
Scene checked(Scene out, const std::filesystem::path& file) {
  std::string from_file;  // checked as the [[particles]] list it has become, without a copy
  std::swap(from_file, out.fill.from_file);
  try {
    validate_scene(out);
  } catch (const SceneError& e) {
    throw SceneError("fill.from_file", "fill.from_file = \"" + file.string() +
                                           "\": its grains do not fit this scene (particles[i] "
                                           "is the file's row i): " +
                                           e.what());
  }
  std::swap(from_file, out.fill.from_file);
  return out;
}

}  // namespace

Scene scene_with_particles_from_file(const Scene& scene) {
  const std::filesystem::path file = scene.fill.from_file;
  if (file.empty() || !std::filesystem::exists(file))
    throw std::invalid_argument("fill.from_file = \"" + file.string() + "\": no such file");
  Scene out = scene;
  out.fill.initial = InitialState::kParticleList;
  out.fill.particles.clear();
  if (io::is_checkpoint_file(file)) {
    // The state only: the run that wrote it need not pass today's scene checks (an Omega
    // steered to a value since refused), and its scene is compared with nothing here.
    const SimulationState st = io::read_checkpoint_unchecked(file);
    const auto& p = st.particles;
    for (std::size_t i = 0; i < p.size(); ++i) {
      ParticleSpec q;
      q.r = {p.x[i], p.y[i], p.z[i]};
      q.v = {p.vx[i], p.vy[i], p.vz[i]};
      q.w = {p.wx[i], p.wy[i], p.wz[i]};
      q.diameter = p.diameter[i];
      q.species = static_cast<Species>(p.species[i]);
      out.fill.particles.push_back(q);
    }
    return checked(std::move(out), file);
  }
  io::H5mdReader reader(file);
  if (reader.info().frames == 0)
    throw std::invalid_argument("fill.from_file = \"" + file.string() + "\": no frames in file");
  const auto f = reader.frame(reader.info().frames - 1);
  if (f.diameter.size() != f.x.size() || f.species.size() != f.x.size())
    throw std::invalid_argument("fill.from_file = \"" + file.string() +
                                "\": snapshot lacks diameter or species");
  for (std::size_t i = 0; i < f.x.size(); ++i) {
    ParticleSpec q;
    q.r = {f.x[i], f.y[i], f.z[i]};
    if (f.vx.size() == f.x.size()) q.v = {f.vx[i], f.vy[i], f.vz[i]};
    q.diameter = f.diameter[i];
    q.species = static_cast<Species>(f.species[i]);
    out.fill.particles.push_back(q);
  }
  return checked(std::move(out), file);
}

}  // namespace grancyl
