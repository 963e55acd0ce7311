// Measurements of a Simulation that are not observables of the paper: energies (for the
// conservation tests) and neighbour-list statistics.
#include <cmath>
#include <cstdint>

#include "simulation_impl.hpp"

namespace grancyl {

NeighbourStats Simulation::neighbour_stats() const {
  const auto& m = *impl_;
  NeighbourStats st;
  const std::size_t n = m.p.size();
  if (n == 0) return st;
  std::size_t contacts = 0;
  for (std::size_t i = 0; i < n; ++i)
    for (std::uint32_t q = m.nl.start[i]; q < m.nl.start[i + 1]; ++q) {
      const std::uint32_t j = m.nl.partner[q];
      double dz = m.p.z[i] - m.p.z[j];
      if (m.features.periodic) dz -= m.L * std::nearbyint(dz / m.L);
      const double dx = m.p.x[i] - m.p.x[j], dy = m.p.y[i] - m.p.y[j];
      const double dij = 0.5 * m.grow * (m.p.diameter[i] + m.p.diameter[j]);
      if (dx * dx + dy * dy + dz * dz < dij * dij) ++contacts;
    }
  st.neighbours_per_particle = static_cast<double>(m.nl.pairs()) / static_cast<double>(n);
  st.contacts_per_particle = 2.0 * static_cast<double>(contacts) / static_cast<double>(n);
  st.wall_candidates = static_cast<double>(m.wall_list.size()) / static_cast<double>(n);
  st.rebuilds = m.rebuilds;
  auto cap = [](const auto& v) { return v.capacity() * sizeof(v[0]); };
  const auto& p = m.p;
  std::size_t bytes = 0;
  for (const auto* v :
       {&p.x,        &p.y,           &p.z,     &p.vx,    &p.vy,     &p.vz,  &p.wx,      &p.wy,
        &p.wz,       &p.fx,          &p.fy,    &p.fz,    &p.tx,     &p.ty,  &p.tz,      &p.diameter,
        &p.inv_mass, &p.inv_inertia, &p.uwx,   &p.uwy,   &p.uwz,    &m.hux, &m.huy,     &m.huz,
        &m.pfx,      &m.pfy,         &m.pfz,   &m.pwx,   &m.pwy,    &m.pwz, &m.old_hux, &m.old_huy,
        &m.old_huz,  &m.ref_x,       &m.ref_y, &m.ref_z, &m.scratch})
    bytes += cap(*v);
  bytes += cap(p.species) + cap(p.id) + cap(m.old_start) + cap(m.old_partner) + cap(m.wall_list) +
           cap(m.cap_list) + cap(m.perm) + cap(m.inv_perm) + cap(m.scratch_u32) + cap(m.owner) +
           cap(m.species32) + cap(m.rec_store) + m.nl.bytes() + m.lattice_slips.bytes();
  for (const auto* parts : {&m.wall_parts, &m.cap_parts})
    for (const auto& v : *parts) bytes += cap(v);
  st.bytes = bytes;
  st.wall_slot_overflows = m.lattice_overflows;
  st.wall_backstop_contacts = m.lattice_backstops;
  return st;
}

double Simulation::kinetic_energy() const {
  const auto& p = impl_->p;
  double e = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double m = 1.0 / p.inv_mass[i], I = 1.0 / p.inv_inertia[i];
    e += 0.5 * m * (p.vx[i] * p.vx[i] + p.vy[i] * p.vy[i] + p.vz[i] * p.vz[i]);
    e += 0.5 * I * (p.wx[i] * p.wx[i] + p.wy[i] * p.wy[i] + p.wz[i] * p.wz[i]);
  }
  return e;
}

double Simulation::potential_energy() const {
  const auto& m = *impl_;
  const auto& p = m.p;
  double e = 0;
  const std::size_t n = p.size();
  for (std::size_t i = 0; i < n; ++i) {
    e += m.g * (1.0 / p.inv_mass[i]) * p.y[i];
    for (std::uint32_t q = m.nl.start[i]; q < m.nl.start[i + 1]; ++q) {
      const std::uint32_t j = m.nl.partner[q];
      double dz = p.z[i] - p.z[j];
      if (m.features.periodic) dz -= m.L * std::nearbyint(dz / m.L);
      const double dx = p.x[i] - p.x[j], dy = p.y[i] - p.y[j];
      const double dist = std::sqrt(dx * dx + dy * dy + dz * dz);
      const double dij = 0.5 * m.grow * (p.diameter[i] + p.diameter[j]);
      if (dist < dij) e += 0.5 * m.scene.force.k_n * (dij - dist) * (dij - dist);
    }
    const double dd = m.grow * p.diameter[i];
    const double gap = m.R - std::sqrt(p.x[i] * p.x[i] + p.y[i] * p.y[i]);
    if (m.grain_wall) {
      // Each lattice grain in contact, as a pair (f_v at d_ij = (d_i + d_w) / 2), and the
      // backstop at the lattice's centre surface (met at d_i / 2; its k_n is the caps').
      const double dij = 0.5 * (dd + m.lattice.d_w);
      m.lattice.for_each_near(p.x[i], p.y[i], p.z[i], dij, m.wall_angle,
                              [&](double bx, double by, double bz, std::uint32_t) {
                                const double dx = p.x[i] - bx, dy = p.y[i] - by, dz = p.z[i] - bz;
                                const double dist = std::sqrt(dx * dx + dy * dy + dz * dz);
                                e += 0.5 * m.scene.force.k_n * (dij - dist) * (dij - dist);
                              });
      if (gap < 0.5 * dd) e += 0.5 * m.cap_k_n * (0.5 * dd - gap) * (0.5 * dd - gap);
    } else if (gap < dd) {
      e += 0.5 * m.scene.force.k_n * (dd - gap) * (dd - gap);
    }
    if (!m.features.periodic) {
      if (p.z[i] < dd) e += 0.5 * m.scene.force.k_n * (dd - p.z[i]) * (dd - p.z[i]);
      if (m.L - p.z[i] < dd)
        e += 0.5 * m.scene.force.k_n * (dd - m.L + p.z[i]) * (dd - m.L + p.z[i]);
    }
  }
  return e;
}

}  // namespace grancyl
