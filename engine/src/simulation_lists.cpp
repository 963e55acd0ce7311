// Neighbour and boundary-candidate lists, rebuilt when grains have moved by a skin, and the
// per-pair slip u_ij carried across a rebuild.
#include <omp.h>

#include <cmath>

#include "simulation_impl.hpp"

namespace grancyl {

void Simulation::Impl::resize_pair_buffers() {
  const std::size_t np = nl.pairs();
  if (owner.capacity() < np) owner.reserve(detail::with_headroom(np));
  owner.resize(np);
  const std::size_t n = p.size();
  species32.resize(n);
#pragma omp parallel for schedule(static) num_threads(threads)
  for (std::size_t i = 0; i < n; ++i) {
    species32[i] = p.species[i];
    for (std::uint32_t q = nl.start[i]; q < nl.start[i + 1]; ++q)
      owner[q] = static_cast<std::uint32_t>(i);
  }
  for (auto* v : {&pfx, &pfy, &pfz, &pwx, &pwy, &pwz}) {
    if (v->capacity() < np) v->reserve(detail::with_headroom(np));
    v->resize(np);
  }
  if (features.history)
    for (auto* v : {&hux, &huy, &huz}) {
      if (v->capacity() < np) v->reserve(detail::with_headroom(np));
      v->resize(np);
    }
}

void Simulation::Impl::build_lists_from(const std::vector<double>& rx,
                                        const std::vector<double>& ry,
                                        const std::vector<double>& rz) {
  // The list uses full-size cutoffs even while grains grow, so no contact can be missed.
  nl.build(rx.data(), ry.data(), rz.data(), p.diameter.data(), p.size(), 1.0, threads);
  // Boundary candidates: a grain can move up to a whole skin before the next rebuild. Each
  // thread lists its own block of grains; the blocks are joined in order.
  const std::size_t n = p.size();
  const double margin = nl.skin;
  if (static_cast<int>(wall_parts.size()) < threads)
    wall_parts.resize(threads), cap_parts.resize(threads);
#pragma omp parallel num_threads(threads)
  {
    const int t = omp_get_thread_num(), nt = omp_get_num_threads();
    auto& wall = wall_parts[t];
    auto& cap = cap_parts[t];
    wall.clear();
    cap.clear();
    // Room for the whole block at once: a bed that shifts towards the wall must not make a
    // later rebuild allocate (no allocation in the step loop).
    const std::size_t begin = n * t / nt, end = n * (t + 1) / nt;
    if (wall.capacity() < end - begin) wall.reserve(end - begin);
    if (cap.capacity() < end - begin) cap.reserve(end - begin);
    for (std::size_t i = begin; i < end; ++i) {
      const double reach = wall_reach(p.diameter[i]) + margin;
      const double rho = std::sqrt(rx[i] * rx[i] + ry[i] * ry[i]);
      if (R - rho < reach) {
        wall.push_back(static_cast<std::uint32_t>(i));
      } else {
        p.uwx[i] = p.uwy[i] = p.uwz[i] = 0.0;
        if (lattice_history) lattice_slips.clear(i);
      }
      // The caps are smooth whatever the curved wall is: contact below d_i (cap_forces).
      const double cap_reach = p.diameter[i] + margin;
      if (!features.periodic && (rz[i] < cap_reach || rz[i] > L - cap_reach))
        cap.push_back(static_cast<std::uint32_t>(i));
    }
  }
  wall_list.clear();
  cap_list.clear();
  if (wall_list.capacity() < n) wall_list.reserve(n);
  if (cap_list.capacity() < n) cap_list.reserve(n);
  for (int t = 0; t < threads; ++t) {
    wall_list.insert(wall_list.end(), wall_parts[t].begin(), wall_parts[t].end());
    cap_list.insert(cap_list.end(), cap_parts[t].begin(), cap_parts[t].end());
  }
}

void Simulation::Impl::rebuild(bool keep_forces) {
  check_contained();
  const std::size_t n = p.size();
  if (features.periodic)
    for (std::size_t i = 0; i < n; ++i) p.z[i] -= L * std::floor(p.z[i] / L);
  nl.sort_order(p, perm, threads);
  // Forces are recomputed right after a rebuild, except in a restart that keeps the saved ones.
  p.permute(perm, scratch, scratch_u32, threads, keep_forces);
  if (lattice_history) {
    if (lattice_slips.grains() != n)
      lattice_slips.resize(n);
    else
      lattice_slips.permute(perm);
  }
  records_current = false;
  if (features.history) {
    old_start.swap(nl.start);
    old_partner.swap(nl.partner);
    old_hux.swap(hux);
    old_huy.swap(huy);
    old_huz.swap(huz);
  }
  ref_x.resize(n);
  ref_y.resize(n);
  ref_z.resize(n);
#pragma omp parallel for schedule(static) num_threads(threads)
  for (std::size_t i = 0; i < n; ++i) {
    ref_x[i] = p.x[i];
    ref_y[i] = p.y[i];
    ref_z[i] = p.z[i];
  }
  build_lists_from(ref_x, ref_y, ref_z);
  resize_pair_buffers();
  if (features.history) transfer_history();
  ++rebuilds;
  need_rebuild = false;
}

void Simulation::Impl::transfer_history() {
  // New pair (i, j) had old indices (perm[i], perm[j]); find it in either old owner's list.
  const std::size_t n = p.size();
  const bool have_old = old_start.size() == n + 1;
#pragma omp parallel for schedule(static) num_threads(threads)
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint32_t io = perm[i];
    for (std::uint32_t q = nl.start[i]; q < nl.start[i + 1]; ++q) {
      double ux = 0, uy = 0, uz = 0;
      if (have_old) {
        const std::uint32_t jo = perm[nl.partner[q]];
        bool found = false;
        for (std::uint32_t k = old_start[io]; k < old_start[io + 1]; ++k)
          if (old_partner[k] == jo) {
            ux = old_hux[k];
            uy = old_huy[k];
            uz = old_huz[k];
            found = true;
            break;
          }
        if (!found)
          for (std::uint32_t k = old_start[jo]; k < old_start[jo + 1]; ++k)
            if (old_partner[k] == io) {
              ux = -old_hux[k];
              uy = -old_huy[k];
              uz = -old_huz[k];
              break;
            }
      }
      hux[q] = ux;
      huy[q] = uy;
      huz[q] = uz;
    }
  }
}

}  // namespace grancyl
