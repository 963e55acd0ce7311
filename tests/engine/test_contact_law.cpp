// The contact evaluator against the paper's Eqs. (1)-(5), term by term.
#include <gtest/gtest.h>

#include <cmath>

#include "contact_law.hpp"

using grancyl::detail::ContactCoefficients;
using grancyl::detail::cross;
using grancyl::detail::dot;
using grancyl::detail::evaluate_contact;
using grancyl::detail::Vec3;

namespace {

ContactCoefficients coeffs() {
  ContactCoefficients c;
  c.k_n = 1000;
  c.gamma_n = 5;
  c.gamma_s = 2;
  c.mu = 0.5;
  c.k_g = 500;
  c.u_reset = 0.1;
  return c;
}

double norm(Vec3 a) {
  return std::sqrt(dot(a, a));
}

}  // namespace

TEST(ContactLaw, NormalSpringAndDamping) {
  const auto c = coeffs();
  Vec3 u{0, 0, 0};
  // Overlap 0.05 along x, approaching at 0.3: f = k_n delta - gamma_n (r_hat . v).
  const auto r = evaluate_contact<true, false, false>({0.95, 0, 0}, 0.95, 1.0, {-0.3, 0, 0},
                                                      {0, 0, 0}, c, 0.005, u);
  EXPECT_NEAR(r.f.x, 1000 * 0.05 + 5 * 0.3, 1e-12);
  EXPECT_EQ(r.f.y, 0.0);
  EXPECT_EQ(r.ft.x, 0.0);
}

TEST(ContactLaw, SlidingFrictionLinearBelowCap) {
  auto c = coeffs();
  Vec3 u{0, 0, 0};
  // Slow tangential slip 0.01 along y: gamma_s |v_s| = 0.02 << mu |f_n| = 25.
  const auto r = evaluate_contact<true, true, false>({0.95, 0, 0}, 0.95, 1.0, {0, 0.01, 0},
                                                     {0, 0, 0}, c, 0.005, u);
  EXPECT_NEAR(r.ft.y, -2 * 0.01, 1e-15);
  EXPECT_NEAR(r.f.x, 50.0, 1e-12);
}

TEST(ContactLaw, SlidingFrictionCappedByCoulomb) {
  auto c = coeffs();
  Vec3 u{0, 0, 0};
  // Fast slip 100: gamma_s |v_s| = 200 > mu |f_n| = 0.5 * 50 = 25.
  const auto r = evaluate_contact<true, true, false>({0.95, 0, 0}, 0.95, 1.0, {0, 0, 100},
                                                     {0, 0, 0}, c, 0.005, u);
  EXPECT_NEAR(norm(r.ft), 25.0, 1e-12);
  EXPECT_LT(r.ft.z, 0.0);
}

TEST(ContactLaw, SurfaceVelocityIncludesBothSpins) {
  // Eq. (4): spins that roll the surfaces along each other without slip give v_s = 0.
  // r_ij = (1,0,0), equal diameters; v_ij = wbar x r_ij makes v_s vanish.
  auto c = coeffs();
  c.k_g = 0;
  Vec3 u{0, 0, 0};
  const Vec3 wbar{0, 0, 2.0};
  const Vec3 rij{0.98, 0, 0};
  const Vec3 vij = cross(wbar, rij);
  const auto r = evaluate_contact<true, true, false>(rij, 0.98, 1.0, vij, wbar, c, 0.005, u);
  EXPECT_NEAR(norm(r.ft), 0.0, 1e-12);
  // Opposite spin doubles the slip instead.
  const auto r2 = evaluate_contact<true, true, false>(rij, 0.98, 1.0, {0, 0, 0}, wbar, c, 0.005, u);
  EXPECT_NEAR(r2.ft.y, 2 * 1.96, 1e-12);  // v_s = -wbar x r = (0, -1.96, 0), f_s = -gamma_s v_s
}

TEST(ContactLaw, HistoryAccumulatesAndRestores) {
  auto c = coeffs();
  c.gamma_s = 0;  // isolate f_g
  Vec3 u{0, 0, 0};
  const double dt = 0.005;
  const Vec3 vs{0, 0.4, 0};
  for (int k = 1; k <= 10; ++k) {
    const auto r =
        evaluate_contact<true, true, true>({0.9, 0, 0}, 0.9, 1.0, vs, {0, 0, 0}, c, dt, u);
    EXPECT_NEAR(u.y, 0.4 * dt * k, 1e-14);
    // |f_g| = k_g |u| = 500 * 0.002 k, below the cap mu |f_n| = 0.5 * 100 = 50 for k <= 50.
    EXPECT_NEAR(r.ft.y, -500 * u.y, 1e-12);
  }
}

TEST(ContactLaw, HistoryForceCappedByCoulomb) {
  auto c = coeffs();
  c.gamma_s = 0;
  Vec3 u{0, 0.09, 0};  // k_g |u| = 45 > mu |f_n| = 0.5 * 10 = 5
  const auto r = evaluate_contact<true, true, true>({0.99, 0, 0}, 0.99, 1.0, {0, 0, 0}, {0, 0, 0},
                                                    c, 0.005, u);
  EXPECT_NEAR(norm(r.ft), 0.5 * 1000 * 0.01, 1e-9);
  EXPECT_NEAR(u.y, 0.09, 1e-15);  // the cap limits the force, not the stored slip
}

TEST(ContactLaw, HistoryResetsPastLimit) {
  auto c = coeffs();
  Vec3 u{0, 0.0999, 0};
  const auto r = evaluate_contact<true, false, true>({0.9, 0, 0}, 0.9, 1.0, {0, 0.1, 0}, {0, 0, 0},
                                                     c, 0.005, u);
  EXPECT_EQ(u.y, 0.0);  // 0.0999 + 0.0005 > 0.1: reset to zero
  EXPECT_EQ(r.ft.y, 0.0);
}

TEST(ContactLaw, TotalTransverseForceIsSumOfParts) {
  auto c = coeffs();
  Vec3 u{0, 0.01, 0};
  const Vec3 vs{0, 0.2, 0};
  const auto r =
      evaluate_contact<true, true, true>({0.9, 0, 0}, 0.9, 1.0, vs, {0, 0, 0}, c, 0.005, u);
  const double fs = -2 * 0.2;               // gamma_s |v_s| = 0.4 < cap 50
  const double fg = -500 * (0.01 + 0.001);  // u after this step
  EXPECT_NEAR(r.ft.y, fs + fg, 1e-12);
}
