// The paper's contact force, Eqs. (1)-(5), as one inlined evaluator shared by particle pairs
// and the curved wall. Switches are template parameters so a scene pays only for the terms
// it uses (the kernel instantiation is chosen once per run).
#pragma once

#include <algorithm>
#include <cmath>

namespace grancyl::detail {

struct Vec3 {
  double x, y, z;
};
inline Vec3 operator+(Vec3 a, Vec3 b) {
  return {a.x + b.x, a.y + b.y, a.z + b.z};
}
inline Vec3 operator-(Vec3 a, Vec3 b) {
  return {a.x - b.x, a.y - b.y, a.z - b.z};
}
inline Vec3 operator*(double s, Vec3 a) {
  return {s * a.x, s * a.y, s * a.z};
}
inline double dot(Vec3 a, Vec3 b) {
  return a.x * b.x + a.y * b.y + a.z * b.z;
}
inline Vec3 cross(Vec3 a, Vec3 b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}

// Coefficients of one contact type (species pair, or species-wall), derived once per run.
struct ContactCoefficients {
  double k_n = 0;      // Eq. (1)
  double gamma_n = 0;  // Eq. (2)
  double gamma_s = 0;  // Eq. (3)
  double mu = 0;       // Coulomb cap of f_s and f_g
  double k_g = 0;      // f_g = -k_g u
  double u_reset = 0.1;
};

// What a contact does to particle i (particle j, if any, gets the opposite force).
struct ContactForce {
  Vec3 f;   // f_n + f_t on i
  Vec3 ft;  // transverse part f_t = f_s + f_g (for the torques)
};

// Evaluates one contact.
//   rij    r_i - r_j (|rij| = dist < d_ij)
//   vij    v_i - v_j
//   wbar   (d_i w_i + d_j w_j) / (d_i + d_j), Eq. (4)
//   u      accumulated slip u_ij, updated in place when kHistory (Eq. 5)
template <bool kDamping, bool kFriction, bool kHistory>
inline ContactForce evaluate_contact(Vec3 rij, double dist, double d_ij, Vec3 vij, Vec3 wbar,
                                     const ContactCoefficients& c, double dt, Vec3& u) {
  const double inv_dist = 1.0 / dist;
  const Vec3 n = inv_dist * rij;                     // r_hat_ij
  const double vn = dot(n, vij);                     // r_hat . v_ij
  double fn_mag = c.k_n * (d_ij - dist);             // Eq. (1): f_v
  if constexpr (kDamping) fn_mag -= c.gamma_n * vn;  // Eq. (2): f_d
  ContactForce out{fn_mag * n, {0, 0, 0}};
  if constexpr (kFriction || kHistory) {
    const double cap = c.mu * std::abs(fn_mag);  // mu |f_n|
    // Eq. (4): relative transverse surface velocity.
    const Vec3 vs = vij - vn * n - cross(wbar, rij);
    if constexpr (kFriction) {
      // Eq. (3): f_s = -min(gamma_s |v_s|, mu |f_n|) v_hat_s.
      const double vs2 = dot(vs, vs);
      if (vs2 > 0.0) {
        const double vs_mag = std::sqrt(vs2);
        const double fs_mag = std::min(c.gamma_s * vs_mag, cap);
        out.ft = (-fs_mag / vs_mag) * vs;
      }
    }
    if constexpr (kHistory) {
      // Eq. (5): u accumulates v_s dt over the contact; reset past u_reset (ratcheting).
      u = u + dt * vs;
      const double u2 = dot(u, u);
      if (u2 > c.u_reset * c.u_reset) {
        u = {0, 0, 0};
      } else if (u2 > 0.0) {
        // f_g = -k_g u, |f_g| capped by mu |f_n|.
        const double fg_mag = c.k_g * std::sqrt(u2);
        const double scale = fg_mag > cap ? cap / fg_mag : 1.0;
        out.ft = out.ft - (c.k_g * scale) * u;
      }
    }
    out.f = out.f + out.ft;
  }
  return out;
}

}  // namespace grancyl::detail
