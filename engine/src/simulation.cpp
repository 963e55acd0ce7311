#include "grancyl/simulation.hpp"

#include <omp.h>

#include <algorithm>
#include <numbers>
#include <stdexcept>
#include <unordered_map>

#include "initial_state.hpp"
#include "simulation_impl.hpp"

namespace grancyl {

using detail::Vec3;

Simulation::Simulation(const Scene& scene) : impl_(std::make_unique<Impl>()) {
  auto& m = *impl_;
  m.configure(scene);
  std::vector<ParticleSpec> specs;
  if (scene.fill.initial == InitialState::kParticleList) {
    specs = scene.fill.particles;
  } else if (scene.fill.initial == InitialState::kFromFile) {
    throw std::invalid_argument(
        "fill.from_file: load the file with grancyl::io (RunDriver does) and pass its particles "
        "as fill.particles");
  } else {
    auto init = detail::make_lattice_state(scene);
    specs = std::move(init.particles);
    m.grow = init.grow;
  }
  m.set_particles(std::move(specs));
  m.choose_packing();
  double d_max = 0;
  for (double d : m.p.diameter) d_max = std::max(d_max, d);
  m.nl.configure(scene.drum.diameter, scene.drum.length, scene.drum.periodic,
                 d_max + scene.neighbour.skin, scene.neighbour.skin);
  m.rebuild();
  m.compute_forces();  // forces at t = 0 for the first half-kick
}

Simulation::Simulation(const Scene& scene, SimulationState state)
    : impl_(std::make_unique<Impl>()) {
  auto& m = *impl_;
  m.configure(scene);
  m.p = std::move(state.particles);
  m.choose_packing();
  m.step = state.step;
  m.time = state.time;
  m.omega = state.omega;
  m.phase = state.phase;
  m.wall_angle = state.wall_angle;
  m.grow = state.grow;
  double d_max = 0;
  for (double d : m.p.diameter) d_max = std::max(d_max, d);
  m.nl.configure(scene.drum.diameter, scene.drum.length, scene.drum.periodic,
                 d_max + scene.neighbour.skin, scene.neighbour.skin);
  m.ref_x = std::move(state.ref_x);
  m.ref_y = std::move(state.ref_y);
  m.ref_z = std::move(state.ref_z);
  if (m.lattice_history) m.lattice_slips.resize(m.p.size());
  if (m.ref_x.size() != m.p.size() ||
      !m.nl.in_cell_order(m.ref_x.data(), m.ref_y.data(), m.ref_z.data(), m.p.size())) {
    // No reference positions, or a state sorted for another cell grid (another build or
    // skin): start a fresh list. The history is restored below by particle ids.
    m.rebuild(/*keep_forces=*/true);
  } else {
    m.build_lists_from(m.ref_x, m.ref_y, m.ref_z);
    m.resize_pair_buffers();
    m.need_rebuild = false;
  }
  if (m.lattice_history) {
    std::unordered_map<std::uint32_t, std::size_t> index;
    index.reserve(m.p.size());
    for (std::size_t i = 0; i < m.p.size(); ++i) index[m.p.id[i]] = i;
    for (const auto& c : state.wall_contacts) {
      const auto it = index.find(c.id);
      if (it != index.end()) m.lattice_slips.put(it->second, c.site, {c.ux, c.uy, c.uz});
    }
  }
  if (m.features.history) {
    std::unordered_map<std::uint64_t, const ContactRecord*> by_pair;
    by_pair.reserve(state.contacts.size() * 2);
    for (const auto& c : state.contacts)
      by_pair[(static_cast<std::uint64_t>(c.id_i) << 32) | c.id_j] = &c;
    const std::size_t n = m.p.size();
    for (std::size_t i = 0; i < n; ++i)
      for (std::uint32_t q = m.nl.start[i]; q < m.nl.start[i + 1]; ++q) {
        const std::uint64_t a = m.p.id[i], b = m.p.id[m.nl.partner[q]];
        double sgn = 1.0;
        auto it = by_pair.find((a << 32) | b);
        if (it == by_pair.end()) {
          it = by_pair.find((b << 32) | a);
          sgn = -1.0;
        }
        if (it == by_pair.end()) {
          m.hux[q] = m.huy[q] = m.huz[q] = 0.0;
          continue;
        }
        m.hux[q] = sgn * it->second->ux;
        m.huy[q] = sgn * it->second->uy;
        m.huz[q] = sgn * it->second->uz;
      }
  }
}

Simulation::~Simulation() = default;
Simulation::Simulation(Simulation&&) noexcept = default;
Simulation& Simulation::operator=(Simulation&&) noexcept = default;

void Simulation::step() {
  impl_->do_step();
}
void Simulation::run(std::int64_t steps) {
  for (std::int64_t k = 0; k < steps; ++k) impl_->do_step();
}
std::int64_t Simulation::step_count() const {
  return impl_->step;
}
double Simulation::time() const {
  return impl_->time;
}
double Simulation::revolutions() const {
  return impl_->phase / (2.0 * std::numbers::pi);
}
double Simulation::diameter_scale() const {
  return impl_->grow;
}
double Simulation::omega() const {
  return impl_->omega;
}
void Simulation::set_omega(double w) {
  impl_->omega = w;
}
const Scene& Simulation::scene() const {
  return impl_->scene;
}
const Particles& Simulation::particles() const {
  return impl_->p;
}
int Simulation::threads() const {
  return impl_->threads;
}
void Simulation::set_threads(int t) {
  impl_->threads = t > 0 ? t : omp_get_max_threads();
}

std::vector<ContactRecord> Simulation::contact_history() const {
  const auto& m = *impl_;
  std::vector<ContactRecord> out;
  if (!m.features.history) return out;
  const std::size_t n = m.p.size();
  for (std::size_t i = 0; i < n; ++i)
    for (std::uint32_t q = m.nl.start[i]; q < m.nl.start[i + 1]; ++q)
      if (m.hux[q] != 0.0 || m.huy[q] != 0.0 || m.huz[q] != 0.0)
        out.push_back({m.p.id[i], m.p.id[m.nl.partner[q]], m.hux[q], m.huy[q], m.huz[q]});
  return out;
}

SimulationState Simulation::save_state() const {
  const auto& m = *impl_;
  SimulationState s;
  s.particles = m.p;
  s.ref_x = m.ref_x;
  s.ref_y = m.ref_y;
  s.ref_z = m.ref_z;
  s.contacts = contact_history();
  m.lattice_slips.for_each([&](std::size_t i, std::uint32_t site, Vec3 u) {
    s.wall_contacts.push_back({m.p.id[i], site, u.x, u.y, u.z});
  });
  s.step = m.step;
  s.time = m.time;
  s.omega = m.omega;
  s.phase = m.phase;
  s.wall_angle = m.wall_angle;
  s.grow = m.grow;
  return s;
}

}  // namespace grancyl
