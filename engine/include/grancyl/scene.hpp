// Typed description of one simulation: the drum, the grains, the force law and the run.
// Everything is in the paper's MD units (length: small-particle diameter scale, mass: a
// particle of diameter 1 has mass 1, g = 5 fixes the time unit). Parsing and validation
// happen once at the boundary (scene_file.hpp); physics code only sees these structs.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace grancyl {

// Species index: the paper's c_i.
enum Species : std::uint8_t { kSmall = 0, kBig = 1 };
inline constexpr int kNumSpecies = 2;

// Nominal small diameter d_s = 2^(1/6) (paper, Parameters section).
inline constexpr double kSmallDiameter = 1.122462048309373;
// Width of the uniform size distribution [d_s - 0.2, d_s] (scaled by b for big grains).
inline constexpr double kDiameterSpread = 0.2;

// How the curved wall meets a grain (docs/model.md, "The curved wall").
enum class WallKind : std::uint8_t {
  kImage,   // an image grain of the grain's own size on the wall surface (grips by friction)
  kGrains,  // a square lattice of fixed grains on the wall surface (grips by shape as well)
};
inline constexpr std::string_view wall_name(WallKind w) {
  return w == WallKind::kGrains ? "grains" : "image";
}

struct DrumParams {
  double diameter = 30.0;  // D, nominal; the effective bore is about D - 1 (docs/model.md)
  double length = 120.0;   // L, nominal; effective length about L - 1
  double omega = 0.2;      // Omega, angular velocity of the curved wall about +z
  bool periodic = false;   // true: axially periodic, no end caps
  WallKind wall = WallKind::kImage;
  double wall_grain_diameter = kSmallDiameter;  // d_w of the lattice grains (WallKind::kGrains)
};

// Per-species-pair coefficients of Eqs. (3)-(5). Index [c_i][c_j], symmetric.
struct ForceParams {
  double k_n = 1000.0;   // Eq. (1) normal stiffness
  double gamma_n = 5.0;  // Eq. (2) normal damping
  double k_g = 500.0;    // tangential restoring force f_g = -k_g u_ij
  double u_reset = 0.1;  // |u_ij| above which the accumulated slip is reset to zero
  std::array<std::array<double, 2>, 2> gamma_s{{{2.0, 2.0}, {2.0, 10.0}}};  // Eq. (3)
  std::array<std::array<double, 2>, 2> mu{{{0.1, 0.1}, {0.1, 0.5}}};        // Coulomb cap
  // Curved-wall coefficients per particle species (default: the species' own cc values).
  std::array<double, 2> gamma_s_wall{{2.0, 10.0}};
  std::array<double, 2> mu_wall{{0.1, 0.5}};
  double k_g_wall = 500.0;
  // Switches: a disabled term contributes nothing (useful for validation cases).
  bool normal_damping = true;     // f_d
  bool sliding_friction = true;   // f_s
  bool tangential_spring = true;  // f_g (also off when k_g == 0)
  bool wall_friction = true;      // tangential forces at the curved wall

  // The paper's default rule: mu ratios follow gamma_s ratios, the largest mu equal to mu_max.
  void set_mu_from_gamma(double mu_max = 0.5);
};

enum class InitialState { kMixed, kPresegregated, kParticleList, kFromFile };
// Its name in a scene file's fill.initial.
inline constexpr std::string_view initial_name(InitialState s) {
  switch (s) {
    case InitialState::kMixed:
      return "mixed";
    case InitialState::kPresegregated:
      return "presegregated";
    case InitialState::kParticleList:
      return "particles";
    case InitialState::kFromFile:
      return "file";
  }
  return "?";
}

// One particle of an explicit initial list (validation cases, states from elsewhere).
struct ParticleSpec {
  std::array<double, 3> r{};
  std::array<double, 3> v{};
  std::array<double, 3> w{};  // angular velocity omega_i
  double diameter = 1.0;
  Species species = kSmall;
};

struct FillParams {
  // Exactly one of n / rho is used. rho maps to N as documented in docs/model.md:
  // N = rho * V_eff / v_mean, V_eff = pi (D-1)^2 (L-1) / 4, v_mean the nominal mean particle
  // volume.
  std::optional<std::int64_t> n;
  std::optional<double> rho;
  double b = 1.8;                      // big/small size ratio
  std::optional<double> big_fraction;  // number fraction; default equal volumes 1/(1+b^3)
  InitialState initial = InitialState::kMixed;
  // The integer settings are 64-bit as read, so that an out-of-range value reaches the
  // validation and its message names the field's own range.
  std::int64_t blocks = 2;     // presegregated: number of alternating axial blocks
  double initial_speed = 0.1;  // magnitude of the random initial velocities
  std::uint64_t seed = 1;
  std::vector<ParticleSpec> particles;  // InitialState::kParticleList
  std::string from_file;                // InitialState::kFromFile (snapshot or checkpoint)
};

struct NeighbourParams {
  double skin = 0.4;  // Verlet skin; rebuild when the two largest displacements sum to it
};

struct OutputParams {
  double sample_interval = 0.5;       // revolutions between observable samples
  double axial_bin = 2.5;             // S_a slice width (paper: about 2.5)
  double radial_bin = 1.0;            // depth bin of the radial profile
  double checkpoint_interval = 50.0;  // revolutions between checkpoints
  std::int64_t checkpoints_kept = 3;
  std::int64_t snapshot_every = 0;  // a snapshot at samples 0, k, 2k, ... (k = this; 0: none)
  std::string author;  // /h5md/author@name of the snapshots (empty: the user running it)
};

struct Scene {
  std::string name = "scene";
  DrumParams drum;
  ForceParams force;
  FillParams fill;
  NeighbourParams neighbour;
  OutputParams output;
  double gravity = 5.0;       // g, along -y
  double dt = 0.005;          // leapfrog step
  double revolutions = 20.0;  // run length n_R
  std::int64_t threads = 0;   // 0: all available
};

// Defaults of the paper's Table I top row.
Scene default_scene();

}  // namespace grancyl
