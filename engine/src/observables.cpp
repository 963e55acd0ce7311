#include "grancyl/observables.hpp"

#include <algorithm>
#include <cmath>

namespace grancyl {

namespace {

int slice_of(double z, double length, int n) {
  const double zz = z - length * std::floor(z / length);  // periodic drums may wander past L
  return std::clamp(static_cast<int>(zz / length * n), 0, n - 1);
}

double volume(double d) {
  return d * d * d;
}  // common factor pi/6 cancels in fractions

// The largest grain: how far above a fitted surface line a surface grain may sit.
double largest_diameter(const ConfigView& c) {
  double d = 0;
  for (double v : c.diameter) d = std::max(d, v);
  return d;
}

double median(std::vector<double>& v) {
  const std::size_t m = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(m), v.end());
  return v[m];
}

}  // namespace

int axial_slice_count(double length, double width) {
  return std::max(1, static_cast<int>(std::lround(length / width)));
}

double axial_segregation(const ConfigView& c, double slice_width) {
  const int n = axial_slice_count(c.drum_length, slice_width);
  std::vector<double> nb(n, 0.0), ns(n, 0.0);
  for (std::size_t i = 0; i < c.z.size(); ++i) {
    const int q = slice_of(c.z[i], c.drum_length, n);
    (c.species[i] ? nb[q] : ns[q]) += 1.0;
  }
  // One species absent: nothing to segregate. 0, as S_r gives, rather than Eq. (6)'s 1.
  const bool both = std::any_of(nb.begin(), nb.end(), [](double v) { return v > 0; }) &&
                    std::any_of(ns.begin(), ns.end(), [](double v) { return v > 0; });
  if (!both) return 0.0;
  const double b3 = c.b * c.b * c.b;
  double num = 0, den = 0;
  for (int q = 0; q < n; ++q) {
    num += std::abs(b3 * nb[q] - ns[q]);  // Eq. (6) numerator, summed over slices
    den += b3 * nb[q] + ns[q];
  }
  return den > 0 ? num / den : 0.0;  // the 1/n of both slice averages cancels
}

double radial_segregation(const ConfigView& c) {
  // Per species: <|rho - rho_cm|^2> in the x-y plane = <x^2 + y^2> - |<(x, y)>|^2.
  double sx[3] = {}, sy[3] = {}, s2[3] = {}, cnt[3] = {};
  for (std::size_t i = 0; i < c.x.size(); ++i) {
    for (int k : {static_cast<int>(c.species[i] ? 1 : 0), 2}) {
      sx[k] += c.x[i];
      sy[k] += c.y[i];
      s2[k] += c.x[i] * c.x[i] + c.y[i] * c.y[i];
      cnt[k] += 1;
    }
  }
  double msd[3];
  for (int k = 0; k < 3; ++k) {
    if (cnt[k] == 0) return 0.0;
    const double mx = sx[k] / cnt[k], my = sy[k] / cnt[k];
    msd[k] = s2[k] / cnt[k] - (mx * mx + my * my);
  }
  return msd[2] > 0 ? (msd[1] - msd[0]) / msd[2] : 0.0;  // Eq. (7)
}

std::vector<double> axial_profile(const ConfigView& c, double slice_width) {
  const int n = axial_slice_count(c.drum_length, slice_width);
  std::vector<double> vb(n, 0.0), vall(n, 0.0);
  for (std::size_t i = 0; i < c.z.size(); ++i) {
    const int q = slice_of(c.z[i], c.drum_length, n);
    const double v = volume(c.diameter[i]);
    vall[q] += v;
    if (c.species[i]) vb[q] += v;
  }
  std::vector<double> out(n);
  for (int q = 0; q < n; ++q) out[q] = vall[q] > 0 ? vb[q] / vall[q] : -1.0;
  return out;
}

SurfaceFit fit_free_surface(const ConfigView& c, double column) {
  // Column tops per axial slice; the median over slices ignores the odd grain in flight.
  const double R = 0.5 * c.drum_diameter;
  const int ncol = std::max(1, static_cast<int>(std::ceil(2 * R / column)));
  const int nsl = axial_slice_count(c.drum_length, 2.5);
  std::vector<double> top(static_cast<std::size_t>(ncol) * nsl, -INFINITY);
  for (std::size_t i = 0; i < c.x.size(); ++i) {
    const int k = std::clamp(static_cast<int>((c.x[i] + R) / column), 0, ncol - 1);
    const int q = slice_of(c.z[i], c.drum_length, nsl);
    auto& t = top[static_cast<std::size_t>(q) * ncol + k];
    t = std::max(t, c.y[i]);
  }
  std::vector<double> col_x, col_y, buf;
  for (int k = 0; k < ncol; ++k) {
    buf.clear();
    for (int q = 0; q < nsl; ++q) {
      const double t = top[static_cast<std::size_t>(q) * ncol + k];
      if (std::isfinite(t)) buf.push_back(t);
    }
    // A column counts as surface if most slices have grains in it.
    if (2 * buf.size() < static_cast<std::size_t>(nsl) || buf.empty()) continue;
    col_x.push_back(-R + (k + 0.5) * column);
    col_y.push_back(median(buf));
  }
  SurfaceFit fit;
  if (col_x.size() < 3) return fit;
  fit.x_min = col_x.front();
  fit.x_max = col_x.back();
  const double w = fit.x_max - fit.x_min;
  const double lo = fit.x_min + w / 6.0, hi = fit.x_max - w / 6.0;  // inner 2/3
  double sx = 0, sy = 0, sxx = 0, sxy = 0, m = 0;
  for (std::size_t k = 0; k < col_x.size(); ++k) {
    if (col_x[k] < lo || col_x[k] > hi) continue;
    sx += col_x[k];
    sy += col_y[k];
    sxx += col_x[k] * col_x[k];
    sxy += col_x[k] * col_y[k];
    m += 1;
  }
  const double det = m * sxx - sx * sx;
  if (m < 2 || det <= 0) return fit;
  fit.slope = (m * sxy - sx * sy) / det;
  fit.intercept = (sy - fit.slope * sx) / m;
  fit.valid = true;
  return fit;
}

std::vector<double> radial_profile(const ConfigView& c, double depth_bin) {
  const int nbins = std::max(1, static_cast<int>(std::ceil(c.drum_diameter / depth_bin)));
  std::vector<double> vb(nbins, 0.0), vall(nbins, 0.0), out(nbins, -1.0);
  const SurfaceFit fit = fit_free_surface(c);
  if (!fit.valid) return out;
  const double norm = 1.0 / std::sqrt(1.0 + fit.slope * fit.slope);
  const double tx = norm, ty = fit.slope * norm;   // along the surface
  const double nx = -fit.slope * norm, ny = norm;  // surface normal, pointing up
  const double cx = 0.5 * (fit.x_min + fit.x_max), cy = fit.intercept + fit.slope * cx;
  double depth_max = 0;
  for (std::size_t i = 0; i < c.x.size(); ++i)
    depth_max = std::max(depth_max, -((c.x[i] - cx) * nx + (c.y[i] - cy) * ny));
  const double half_slab = 0.5 * depth_max;  // slab as wide as the bed is deep
  // The line runs through the median column top, so about half the surface grains sit up to a
  // grain above it: they are the top bin's. Only grains higher still (in flight) are left out.
  const double above = largest_diameter(c);
  for (std::size_t i = 0; i < c.x.size(); ++i) {
    const double dx = c.x[i] - cx, dy = c.y[i] - cy;
    if (std::abs(dx * tx + dy * ty) > half_slab) continue;
    const double depth = -(dx * nx + dy * ny);
    if (depth < -above) continue;  // in flight above the surface
    const int k = std::min(nbins - 1, static_cast<int>(std::max(0.0, depth) / depth_bin));
    const double v = volume(c.diameter[i]);
    vall[k] += v;
    if (c.species[i]) vb[k] += v;
  }
  for (int k = 0; k < nbins; ++k)
    if (vall[k] > 0) out[k] = vb[k] / vall[k];
  return out;
}

SurfaceProfile surface_profile(const ConfigView& c, double column, double slice_width) {
  const double R = 0.5 * c.drum_diameter;
  const int ncol = std::max(1, static_cast<int>(std::ceil(2 * R / column)));
  const int nsl = axial_slice_count(c.drum_length, slice_width);
  // Per cell and species (small, big, either) the highest and second-highest grain centre.
  const std::size_t cells = static_cast<std::size_t>(ncol) * nsl;
  std::vector<double> top[3], next[3];
  for (int s = 0; s < 3; ++s) top[s].assign(cells, -INFINITY), next[s].assign(cells, -INFINITY);
  std::vector<std::uint8_t> top_species(cells, 0);
  for (std::size_t i = 0; i < c.x.size(); ++i) {
    const int k = std::clamp(static_cast<int>((c.x[i] + R) / column), 0, ncol - 1);
    const int q = slice_of(c.z[i], c.drum_length, nsl);
    const std::size_t cell = static_cast<std::size_t>(q) * ncol + k;
    const int sp = c.species[i] ? 1 : 0;
    for (int s : {sp, 2}) {
      if (c.y[i] > top[s][cell]) {
        next[s][cell] = top[s][cell];
        top[s][cell] = c.y[i];
        if (s == 2) top_species[cell] = static_cast<std::uint8_t>(sp);
      } else {
        next[s][cell] = std::max(next[s][cell], c.y[i]);
      }
    }
  }
  const double reach = largest_diameter(c);
  for (std::size_t cell = 0; cell < cells; ++cell) {
    // A grain in flight, more than a grain above everything else in its cell, is not the
    // surface: drop it, for its species and as the cell's top.
    if (top[2][cell] - next[2][cell] > reach) {
      const int sp = top_species[cell];
      top[sp][cell] = next[sp][cell];
      top[2][cell] = next[2][cell];
    }
    // A species is at the surface of a cell only if its top grain is within a grain of the
    // cell's top: in a big band the small grains' top is a buried core, not the surface.
    for (int s = 0; s < 2; ++s)
      if (top[s][cell] < top[2][cell] - reach) top[s][cell] = -INFINITY;
  }
  SurfaceProfile prof;
  prof.x.resize(ncol);
  prof.small.assign(ncol, NAN);
  prof.big.assign(ncol, NAN);
  for (int k = 0; k < ncol; ++k) {
    prof.x[k] = -R + (k + 0.5) * column;
    for (int s = 0; s < 2; ++s) {
      double sum = 0;
      int m = 0;
      for (int q = 0; q < nsl; ++q) {
        const double t = top[s][static_cast<std::size_t>(q) * ncol + k];
        if (std::isfinite(t)) {
          sum += t;
          ++m;
        }
      }
      if (m > 0) (s ? prof.big : prof.small)[k] = sum / m;
    }
  }
  return prof;
}

int count_bands(const std::vector<double>& profile, int min_slices, double threshold,
                AxialEnds ends) {
  const bool ring = ends == AxialEnds::periodic;
  double mean = 0;
  int valid = 0;
  for (double v : profile)
    if (v >= 0) {
      mean += v;
      ++valid;
    }
  if (valid == 0) return 0;
  mean /= valid;
  const int n = static_cast<int>(profile.size());
  std::vector<int> cls(n, 0);
  bool any = false;
  for (int q = 0; q < n; ++q) {
    if (profile[q] < 0) continue;
    if (profile[q] > mean + threshold)
      cls[q] = 1;
    else if (profile[q] < mean - threshold)
      cls[q] = -1;
    any = any || cls[q] != 0;
  }
  if (!any) return 0;
  // The index of slice q, wrapped round a ring, or -1 beyond an end cap.
  auto at = [&](int q) { return ring ? ((q % n) + n) % n : (q >= 0 && q < n ? q : -1); };
  // Neutral slices take the class of the nearest classified slice (left wins ties).
  std::vector<int> filled(cls);
  for (int q = 0; q < n; ++q) {
    if (cls[q] != 0) continue;
    for (int d = 1; d < n; ++d) {
      if (const int l = at(q - d); l >= 0 && cls[l] != 0) {
        filled[q] = cls[l];
        break;
      }
      if (const int r = at(q + d); r >= 0 && cls[r] != 0) {
        filled[q] = cls[r];
        break;
      }
    }
  }
  // On a ring, start at a class boundary so that no run is split across the seam.
  int start = 0;
  if (ring) {
    while (start < n && filled[start] == filled[at(start - 1)]) ++start;
    if (start == n) return 0;  // one class all round: nothing alternates
  }
  // Runs as (class, length); absorb the shortest too-short run until none remain.
  std::vector<std::pair<int, int>> runs;
  for (int k = 0; k < n; ++k) {
    const int q = (start + k) % n;
    if (!runs.empty() && runs.back().first == filled[q])
      ++runs.back().second;
    else
      runs.push_back({filled[q], 1});
  }
  while (runs.size() > 1) {
    const std::size_t m = runs.size();
    std::size_t shortest = 0;
    for (std::size_t k = 1; k < m; ++k)
      if (runs[k].second < runs[shortest].second) shortest = k;
    if (runs[shortest].second >= min_slices) break;
    // Give its slices to the longer neighbour (the left one on a tie), then merge equal
    // neighbours; past an end cap there is only one neighbour.
    const bool has_left = ring || shortest > 0, has_right = ring || shortest + 1 < m;
    const std::size_t left = (shortest + m - 1) % m, right = (shortest + 1) % m;
    const std::size_t into = !has_left ? right
                             : !has_right
                                 ? left
                                 : (runs[left].second >= runs[right].second ? left : right);
    runs[into].second += runs[shortest].second;
    runs.erase(runs.begin() + static_cast<std::ptrdiff_t>(shortest));
    std::vector<std::pair<int, int>> merged;
    for (const auto& r : runs) {
      if (!merged.empty() && merged.back().first == r.first)
        merged.back().second += r.second;
      else
        merged.push_back(r);
    }
    if (ring && merged.size() > 1 && merged.front().first == merged.back().first) {
      merged.front().second += merged.back().second;
      merged.pop_back();
    }
    runs.swap(merged);
  }
  // One run is one composition along the whole drum with local departures (often the slices
  // at the end caps): no bands.
  return runs.size() < 2 ? 0 : static_cast<int>(runs.size());
}

}  // namespace grancyl
