#include "grancyl/particles.hpp"

namespace grancyl {

namespace {
template <class F>
void for_each_double_array(Particles& p, F&& f, bool forces = true) {
  for (auto* a : {&p.x, &p.y, &p.z, &p.vx, &p.vy, &p.vz, &p.wx, &p.wy, &p.wz, &p.diameter,
                  &p.inv_mass, &p.inv_inertia, &p.uwx, &p.uwy, &p.uwz})
    f(*a);
  if (forces)
    for (auto* a : {&p.fx, &p.fy, &p.fz, &p.tx, &p.ty, &p.tz}) f(*a);
}
}  // namespace

void Particles::resize(std::size_t n) {
  for_each_double_array(*this, [n](std::vector<double>& a) { a.resize(n, 0.0); });
  species.resize(n, kSmall);
  id.resize(n, 0);
}

void Particles::push_back(const ParticleSpec& p, std::uint32_t particle_id) {
  const std::size_t k = size();
  resize(k + 1);
  x[k] = p.r[0];
  y[k] = p.r[1];
  z[k] = p.r[2];
  vx[k] = p.v[0];
  vy[k] = p.v[1];
  vz[k] = p.v[2];
  wx[k] = p.w[0];
  wy[k] = p.w[1];
  wz[k] = p.w[2];
  diameter[k] = p.diameter;
  const double m = mass_of_diameter(p.diameter);
  inv_mass[k] = 1.0 / m;
  inv_inertia[k] = 1.0 / inertia_of(m, p.diameter);
  species[k] = p.species;
  id[k] = particle_id;
}

void Particles::permute(const std::vector<std::uint32_t>& perm, std::vector<double>& scratch,
                        std::vector<std::uint32_t>& scratch_u32, int threads, bool forces) {
  const std::size_t n = size();
  scratch.resize(n);
  scratch_u32.resize(n);
  for_each_double_array(
      *this,
      [&](std::vector<double>& a) {
#pragma omp parallel for schedule(static) num_threads(threads)
        for (std::size_t k = 0; k < n; ++k) scratch[k] = a[perm[k]];
        a.swap(scratch);
      },
      forces);
#pragma omp parallel for schedule(static) num_threads(threads)
  for (std::size_t k = 0; k < n; ++k) scratch_u32[k] = id[perm[k]];
  id.swap(scratch_u32);
#pragma omp parallel for schedule(static) num_threads(threads)
  for (std::size_t k = 0; k < n; ++k) scratch_u32[k] = species[perm[k]];
#pragma omp parallel for schedule(static) num_threads(threads)
  for (std::size_t k = 0; k < n; ++k) species[k] = static_cast<std::uint8_t>(scratch_u32[k]);
}

}  // namespace grancyl
