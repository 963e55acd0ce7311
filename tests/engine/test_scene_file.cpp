// Scene files: the examples parse and match the paper's Table I, scenes survive a TOML
// round trip bit for bit, and every class of bad input is rejected with a SceneError that
// names the key and the allowed range.
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "grancyl/fill.hpp"
#include "grancyl/observables.hpp"
#include "grancyl/scene.hpp"
#include "grancyl/scene_file.hpp"
#include "grancyl/simulation.hpp"

namespace grancyl {
namespace {

namespace fs = std::filesystem;

const fs::path kExamples = GRANCYL_EXAMPLES_DIR;

// ------------------------------------------------------------------ helpers

// Bit-for-bit equality: the round trip must not lose even the last ulp.
bool same_bits(double a, double b) {
  return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b);
}

#define EXPECT_SAME_DOUBLE(a, b) \
  EXPECT_TRUE(same_bits((a), (b))) << #a " = " << (a) << " vs " << (b)

void expect_same_vec3(const std::array<double, 3>& a, const std::array<double, 3>& b) {
  for (int i = 0; i < 3; ++i) EXPECT_SAME_DOUBLE(a[i], b[i]);
}

void expect_same_optional(const std::optional<double>& a, const std::optional<double>& b) {
  ASSERT_EQ(a.has_value(), b.has_value());
  if (a) {
    EXPECT_SAME_DOUBLE(*a, *b);
  }
}

void expect_same_forces(const ForceParams& a, const ForceParams& b) {
  EXPECT_SAME_DOUBLE(a.k_n, b.k_n);
  EXPECT_SAME_DOUBLE(a.gamma_n, b.gamma_n);
  EXPECT_SAME_DOUBLE(a.k_g, b.k_g);
  EXPECT_SAME_DOUBLE(a.u_reset, b.u_reset);
  EXPECT_SAME_DOUBLE(a.k_g_wall, b.k_g_wall);
  for (int i = 0; i < 2; ++i) {
    for (int j = 0; j < 2; ++j) {
      EXPECT_SAME_DOUBLE(a.gamma_s[i][j], b.gamma_s[i][j]);
      EXPECT_SAME_DOUBLE(a.mu[i][j], b.mu[i][j]);
    }
    EXPECT_SAME_DOUBLE(a.gamma_s_wall[i], b.gamma_s_wall[i]);
    EXPECT_SAME_DOUBLE(a.mu_wall[i], b.mu_wall[i]);
  }
  EXPECT_EQ(a.normal_damping, b.normal_damping);
  EXPECT_EQ(a.sliding_friction, b.sliding_friction);
  EXPECT_EQ(a.tangential_spring, b.tangential_spring);
  EXPECT_EQ(a.wall_friction, b.wall_friction);
}

void expect_same_fill(const FillParams& a, const FillParams& b) {
  EXPECT_EQ(a.n, b.n);
  expect_same_optional(a.rho, b.rho);
  EXPECT_SAME_DOUBLE(a.b, b.b);
  expect_same_optional(a.big_fraction, b.big_fraction);
  EXPECT_EQ(a.initial, b.initial);
  EXPECT_EQ(a.blocks, b.blocks);
  EXPECT_SAME_DOUBLE(a.initial_speed, b.initial_speed);
  EXPECT_EQ(a.seed, b.seed);
  EXPECT_EQ(a.from_file, b.from_file);
  ASSERT_EQ(a.particles.size(), b.particles.size());
  for (std::size_t i = 0; i < a.particles.size(); ++i) {
    SCOPED_TRACE("particle " + std::to_string(i));
    expect_same_vec3(a.particles[i].r, b.particles[i].r);
    expect_same_vec3(a.particles[i].v, b.particles[i].v);
    expect_same_vec3(a.particles[i].w, b.particles[i].w);
    EXPECT_SAME_DOUBLE(a.particles[i].diameter, b.particles[i].diameter);
    EXPECT_EQ(a.particles[i].species, b.particles[i].species);
  }
}

void expect_same_scene(const Scene& a, const Scene& b) {
  EXPECT_EQ(a.name, b.name);
  EXPECT_SAME_DOUBLE(a.drum.diameter, b.drum.diameter);
  EXPECT_SAME_DOUBLE(a.drum.length, b.drum.length);
  EXPECT_SAME_DOUBLE(a.drum.omega, b.drum.omega);
  EXPECT_EQ(a.drum.periodic, b.drum.periodic);
  EXPECT_EQ(a.drum.wall, b.drum.wall);
  EXPECT_SAME_DOUBLE(a.drum.wall_grain_diameter, b.drum.wall_grain_diameter);
  expect_same_forces(a.force, b.force);
  expect_same_fill(a.fill, b.fill);
  EXPECT_SAME_DOUBLE(a.neighbour.skin, b.neighbour.skin);
  EXPECT_SAME_DOUBLE(a.output.sample_interval, b.output.sample_interval);
  EXPECT_SAME_DOUBLE(a.output.axial_bin, b.output.axial_bin);
  EXPECT_SAME_DOUBLE(a.output.radial_bin, b.output.radial_bin);
  EXPECT_SAME_DOUBLE(a.output.checkpoint_interval, b.output.checkpoint_interval);
  EXPECT_EQ(a.output.checkpoints_kept, b.output.checkpoints_kept);
  EXPECT_EQ(a.output.snapshot_every, b.output.snapshot_every);
  EXPECT_EQ(a.output.author, b.output.author);
  EXPECT_SAME_DOUBLE(a.gravity, b.gravity);
  EXPECT_SAME_DOUBLE(a.dt, b.dt);
  EXPECT_SAME_DOUBLE(a.revolutions, b.revolutions);
  EXPECT_EQ(a.threads, b.threads);
}

void expect_round_trip(const Scene& s) {
  const std::string text = scene_to_toml(s);
  SCOPED_TRACE(text);
  Scene back;
  ASSERT_NO_THROW(back = parse_scene(text, "round-trip.toml"));
  expect_same_scene(s, back);
  EXPECT_EQ(scene_to_toml(back), text);  // and the text is a fixed point
  // Every setting is named, the image wall included; an unset big_fraction says what it means.
  EXPECT_NE(text.find("wall = \""), std::string::npos);
  if (!s.fill.big_fraction && s.fill.initial != InitialState::kParticleList &&
      s.fill.initial != InitialState::kFromFile) {
    EXPECT_NE(text.find("# big_fraction unset: equal volumes"), std::string::npos);
  }
}

// Parses `toml`, expecting rejection naming `key`; every string in `parts` must appear in
// the message.
void expect_rejected(std::string_view toml, std::string_view key,
                     std::initializer_list<std::string_view> parts = {}) {
  SCOPED_TRACE(std::string(toml));
  try {
    parse_scene(toml, "scene.toml");
    ADD_FAILURE() << "accepted, expected an error about " << key;
  } catch (const SceneError& e) {
    EXPECT_EQ(e.key(), key) << e.what();
    const std::string what = e.what();
    EXPECT_EQ(what.rfind("scene.toml: ", 0), 0u) << what;
    EXPECT_NE(what.find(key), std::string::npos) << what;
    for (const auto part : parts) EXPECT_NE(what.find(part), std::string::npos) << what;
  }
}

// validate_scene on a programmatic scene: same checks, no source prefix.
void expect_invalid(const Scene& s, std::string_view key,
                    std::initializer_list<std::string_view> parts = {}) {
  try {
    validate_scene(s);
    ADD_FAILURE() << "accepted, expected an error about " << key;
  } catch (const SceneError& e) {
    EXPECT_EQ(e.key(), key) << e.what();
    const std::string what = e.what();
    EXPECT_EQ(what.rfind(std::string(key), 0), 0u) << what;
    for (const auto part : parts) EXPECT_NE(what.find(part), std::string::npos) << what;
  }
}

// A minimal valid lattice scene followed by extra text.
std::string with_n(std::string_view extra) {
  return "fill.n = 1000\n" + std::string(extra);
}

fs::path fresh_temp_dir(std::string_view name) {
  const fs::path dir = fs::temp_directory_path() / ("grancyl-test-scene-file-" + std::string(name) +
                                                    "-" + std::to_string(std::random_device{}()));
  fs::create_directories(dir);
  return dir;
}

void write_file(const fs::path& p, std::string_view text) {
  std::ofstream out(p, std::ios::binary);
  out << text;
}

// ------------------------------------------------------------------ examples

// Table I of the paper (shared/paper/table1.csv), the columns the scene files encode.
struct Table1Row {
  char id;
  double length, diameter;
  std::int64_t n;
  double b, omega;
  InitialState initial;
  double k_n, k_g, gamma_s_ss, revolutions;
  std::uint64_t seed;
};
constexpr InitialState kMix = InitialState::kMixed;
constexpr InitialState kPre = InitialState::kPresegregated;
const Table1Row kTable1[] = {
    {'A', 240, 40, 71600, 1.8, 0.2, kMix, 1000, 500, 2, 1620, 1},
    {'B', 360, 30, 57600, 1.8, 0.1, kMix, 1000, 500, 2, 2630, 1},
    {'C', 160, 40, 47300, 1.8, 0.1, kMix, 1000, 500, 2, 1800, 1},
    {'D', 120, 30, 35900, 1.8, 0.2, kMix, 1000, 500, 2, 470, 1},
    {'E', 120, 30, 18800, 1.8, 0.2, kMix, 1000, 500, 2, 2940, 1},
    {'F', 120, 30, 18800, 1.8, 0.2, kMix, 1000, 500, 2, 1310, 2},
    {'G', 120, 30, 18800, 1.8, 0.2, kMix, 1000, 500, 2, 1310, 3},
    {'H', 120, 30, 24200, 1.8, 0.2, kMix, 1000, 500, 2, 730, 1},
    {'I', 120, 30, 29300, 1.8, 0.2, kMix, 1000, 500, 2, 590, 1},
    {'J', 120, 30, 18800, 1.8, 0.1, kMix, 1000, 500, 2, 4290, 1},
    {'K', 360, 30, 57600, 1.8, 0.2, kMix, 1000, 500, 2, 2960, 1},
    {'L', 160, 40, 47300, 1.8, 0.2, kMix, 1000, 500, 2, 3320, 1},
    {'M', 120, 30, 18800, 1.8, 0.2, kMix, 1000, 0, 2, 2040, 1},
    {'N', 120, 30, 18800, 1.8, 0.2, kMix, 1000, 0, 2, 1030, 2},
    {'O', 120, 30, 29300, 1.8, 0.2, kMix, 1000, 0, 2, 830, 1},
    {'P', 120, 30, 19200, 1.5, 0.2, kMix, 1000, 500, 2, 6350, 1},
    {'Q', 120, 30, 19200, 1.3, 0.2, kMix, 1000, 500, 2, 2760, 1},
    {'R', 120, 30, 18800, 1.8, 0.2, kMix, 2000, 500, 2, 2610, 1},
    {'S', 120, 30, 18800, 1.8, 0.2, kMix, 1000, 500, 10, 6350, 1},
    {'T', 180, 30, 16800, 1.8, 0.2, kPre, 1000, 500, 2, 2840, 1},
    {'U', 180, 30, 16800, 1.8, 0.2, kPre, 1000, 500, 10, 2440, 1},
    {'V', 160, 40, 27900, 1.8, 0.2, kPre, 1000, 500, 2, 6110, 1},
};

TEST(SceneFileExamples, Table1FilesMatchThePaper) {
  for (const Table1Row& row : kTable1) {
    const std::string id(1, row.id);
    SCOPED_TRACE("run " + id);
    Scene s;
    ASSERT_NO_THROW(s = load_scene_file(kExamples / "table1" / (id + ".toml")));
    EXPECT_NO_THROW(validate_scene(s));
    EXPECT_EQ(s.name, "table1-" + id);
    EXPECT_EQ(s.drum.length, row.length);
    EXPECT_EQ(s.drum.diameter, row.diameter);
    EXPECT_EQ(s.drum.omega, row.omega);
    EXPECT_FALSE(s.drum.periodic);
    EXPECT_EQ(s.fill.n, row.n);
    EXPECT_FALSE(s.fill.rho.has_value());
    EXPECT_EQ(s.fill.b, row.b);
    EXPECT_FALSE(s.fill.big_fraction.has_value());  // equal volumes, as in the paper
    EXPECT_EQ(s.fill.initial, row.initial);
    if (row.initial == kPre) {
      EXPECT_EQ(s.fill.blocks, 2);  // "two axial bands"
    }
    EXPECT_EQ(s.fill.seed, row.seed);
    EXPECT_EQ(s.revolutions, row.revolutions);
    EXPECT_EQ(s.force.k_n, row.k_n);
    EXPECT_EQ(s.force.k_g, row.k_g);
    EXPECT_EQ(s.force.k_g_wall, row.k_g);
    // gamma_s^ss = 10 marks the runs where all gamma_s are 10; otherwise 2, 2, 10.
    const bool all_ten = row.gamma_s_ss == 10;
    EXPECT_EQ(s.force.gamma_s[kSmall][kSmall], row.gamma_s_ss);
    EXPECT_EQ(s.force.gamma_s[kSmall][kBig], all_ten ? 10 : 2);
    EXPECT_EQ(s.force.gamma_s[kBig][kBig], 10);
    EXPECT_DOUBLE_EQ(s.force.mu[kSmall][kSmall], all_ten ? 0.5 : 0.1);
    EXPECT_DOUBLE_EQ(s.force.mu[kSmall][kBig], all_ten ? 0.5 : 0.1);
    EXPECT_DOUBLE_EQ(s.force.mu[kBig][kBig], 0.5);
    EXPECT_EQ(s.force.gamma_s_wall[kSmall], s.force.gamma_s[kSmall][kSmall]);
    EXPECT_EQ(s.force.gamma_s_wall[kBig], s.force.gamma_s[kBig][kBig]);
    EXPECT_EQ(s.force.mu_wall[kSmall], s.force.mu[kSmall][kSmall]);
    EXPECT_EQ(s.force.mu_wall[kBig], s.force.mu[kBig][kBig]);
    // The rest is the paper's default row.
    EXPECT_EQ(s.dt, 0.005);
    EXPECT_EQ(s.gravity, 5.0);
    EXPECT_EQ(s.force.gamma_n, 5.0);
    expect_round_trip(s);
  }
}

TEST(SceneFileExamples, EveryExampleFileParsesAndValidates) {
  int count = 0;
  for (const auto& entry : fs::recursive_directory_iterator(kExamples)) {
    if (entry.path().extension() != ".toml") continue;
    SCOPED_TRACE(entry.path().string());
    Scene s;
    ASSERT_NO_THROW(s = load_scene_file(entry.path()));
    EXPECT_NO_THROW(validate_scene(s));
    expect_round_trip(s);
    ++count;
  }
  EXPECT_GE(count, 23);  // A..V and quick.toml
}

TEST(SceneFileExamples, QuickIsSmall) {
  const Scene s = load_scene_file(kExamples / "quick.toml");
  EXPECT_EQ(s.drum.diameter, 20);
  EXPECT_EQ(s.drum.length, 24);
  const std::int64_t n = resolved_particle_count(s);
  EXPECT_GE(n, 2500);
  EXPECT_LE(n, 3000);
  EXPECT_EQ(s.revolutions, 20);
  EXPECT_EQ(s.output.sample_interval, 0.25);
}

// ------------------------------------------------------------------ defaults

TEST(SceneFileDefaults, OmittedKeysTakeDefaultScene) {
  Scene expected = default_scene();
  expected.fill.n = 1000;
  expected.fill.rho.reset();
  expect_same_scene(parse_scene("fill.n = 1000"), expected);
}

TEST(SceneFileDefaults, DefaultSceneIsValidAndRoundTrips) {
  EXPECT_NO_THROW(validate_scene(default_scene()));
  expect_round_trip(default_scene());
}

TEST(SceneFileDefaults, IntegersAreAcceptedForFloats) {
  const Scene s = parse_scene(with_n("[drum]\ndiameter = 32\nomega = 1"));
  EXPECT_EQ(s.drum.diameter, 32.0);
  EXPECT_EQ(s.drum.omega, 1.0);
}

TEST(SceneFileDefaults, MuFollowsGammaUnlessGiven) {
  // Largest gamma_s is bb = 10, so mu = 0.5 gamma_s / 10.
  Scene s = parse_scene(with_n("[forces]\ngamma_s_ss = 4.0"));
  EXPECT_DOUBLE_EQ(s.force.mu[kSmall][kSmall], 0.2);
  EXPECT_DOUBLE_EQ(s.force.mu[kSmall][kBig], 0.1);
  EXPECT_DOUBLE_EQ(s.force.mu[kBig][kBig], 0.5);
  EXPECT_EQ(s.force.gamma_s_wall[kSmall], 4.0);  // the wall follows the species' own value
  EXPECT_DOUBLE_EQ(s.force.mu_wall[kSmall], 0.2);

  // A given mu overrides only itself; the others still follow gamma_s.
  s = parse_scene(with_n("[forces]\ngamma_s_ss = 4.0\nmu_sb = 0.3"));
  EXPECT_DOUBLE_EQ(s.force.mu[kSmall][kSmall], 0.2);
  EXPECT_EQ(s.force.mu[kSmall][kBig], 0.3);
  EXPECT_EQ(s.force.mu[kBig][kSmall], 0.3);
  EXPECT_DOUBLE_EQ(s.force.mu[kBig][kBig], 0.5);
}

TEST(SceneFileDefaults, WallValuesFollowResolvedParticleValues) {
  Scene s = parse_scene(with_n("[forces]\nmu_bb = 0.7\nk_g = 250.0"));
  EXPECT_EQ(s.force.mu_wall[kBig], 0.7);
  EXPECT_DOUBLE_EQ(s.force.mu_wall[kSmall], 0.1);
  EXPECT_EQ(s.force.k_g_wall, 250.0);

  s = parse_scene(
      with_n("[forces]\nk_g_wall = 100.0\ngamma_s_wall_small = 3.0\ngamma_s_wall_big = 4.0\n"
             "mu_wall_small = 0.25\nmu_wall_big = 0.35"));
  EXPECT_EQ(s.force.k_g, 500.0);
  EXPECT_EQ(s.force.k_g_wall, 100.0);
  EXPECT_EQ(s.force.gamma_s_wall[kSmall], 3.0);
  EXPECT_EQ(s.force.gamma_s_wall[kBig], 4.0);
  EXPECT_EQ(s.force.mu_wall[kSmall], 0.25);
  EXPECT_EQ(s.force.mu_wall[kBig], 0.35);
  EXPECT_EQ(s.force.gamma_s[kBig][kBig], 10.0);  // particle values untouched
}

TEST(SceneFileDefaults, InitialStateInferredFromParticlesOrFile) {
  const Scene list = parse_scene("[[particles]]\nr = [0.0, 0.0, 5.0]");
  EXPECT_EQ(list.fill.initial, InitialState::kParticleList);
  ASSERT_EQ(list.fill.particles.size(), 1u);
  EXPECT_EQ(list.fill.particles[0].species, kSmall);
  EXPECT_EQ(resolved_particle_count(list), 1);

  const Scene file = parse_scene("fill.from_file = \"state.ckpt\"");
  EXPECT_EQ(file.fill.initial, InitialState::kFromFile);
  EXPECT_EQ(file.fill.from_file, "state.ckpt");
}

TEST(SceneFileDefaults, SwitchesAndGravity) {
  const Scene s =
      parse_scene(with_n("gravity = 0\n[forces]\nnormal_damping = false\nsliding_friction = false\n"
                         "tangential_spring = false\nwall_friction = false"));
  EXPECT_EQ(s.gravity, 0.0);
  EXPECT_FALSE(s.force.normal_damping);
  EXPECT_FALSE(s.force.sliding_friction);
  EXPECT_FALSE(s.force.tangential_spring);
  EXPECT_FALSE(s.force.wall_friction);
}

// ------------------------------------------------------------------ round trip

Scene unusual_scene() {
  Scene s = default_scene();
  s.name = "odd \"name\" with \\ and ünïcode";
  s.dt = 0.1 / 3;
  s.gravity = 0.1 + 0.2;
  s.revolutions = 1e-3 + 1e-17;
  s.threads = 7;
  s.drum = {31.000000000000004, 123.45678901234567, -0.19999999999999998, true};
  s.fill.n.reset();
  s.fill.rho = 0.3000000000000001;
  s.fill.b = 1.7999999999999998;
  s.fill.big_fraction = 1.0 / 7;
  s.fill.initial = InitialState::kPresegregated;
  s.fill.blocks = 5;
  s.fill.initial_speed = 5e-324;  // the smallest denormal
  s.fill.seed = std::numeric_limits<std::uint64_t>::max();
  s.force.k_n = 1234.5678;
  s.force.gamma_n = 0;
  s.force.k_g = 1e-300;
  s.force.k_g_wall = 499.99999999999994;
  s.force.u_reset = 0.1 + 1e-16;
  s.force.gamma_s = {{{2.5, 3.25}, {3.25, 9.75}}};
  s.force.mu = {{{0.11, 0.22}, {0.22, 0.33}}};  // not the gamma rule: must survive as given
  s.force.gamma_s_wall = {1.0 / 3, 2.0 / 3};
  s.force.mu_wall = {0.0, 10.0};
  s.force.normal_damping = false;
  s.force.wall_friction = false;
  s.neighbour.skin = 0.30000000000000004;
  s.output = {1.0 / 9, 2.4999999999999996, 0.7, 12.5, 1, 3, "J. \"Jo\" M\u00fcller \\ lab"};
  return s;
}

TEST(SceneFileRoundTrip, UnusualValuesSurviveBitForBit) {
  const Scene s = unusual_scene();
  ASSERT_NO_THROW(validate_scene(s));
  expect_round_trip(s);
}

TEST(SceneFileRoundTrip, LatticeWall) {
  Scene s = parse_scene(with_n("drum.wall = \"grains\"\ndrum.wall_grain_diameter = 1.3\n"
                               "forces.k_g_wall = 0"),
                        "wall.toml");
  EXPECT_EQ(s.drum.wall, WallKind::kGrains);
  EXPECT_EQ(s.drum.wall_grain_diameter, 1.3);
  expect_round_trip(s);
  EXPECT_EQ(parse_scene(with_n(""), "w.toml").drum.wall, WallKind::kImage);  // the default
}

TEST(SceneFileErrors, LatticeWall) {
  expect_rejected(with_n("drum.wall = \"bumpy\""), "drum.wall", {"\"image\", \"grains\""});
  expect_rejected(with_n("drum.wall = 3"), "drum.wall");
  expect_rejected(with_n("drum.wall = \"grains\"\ndrum.wall_grain_diameter = 2.5"),
                  "drum.wall_grain_diameter", {"[0.2, 2]", "holes"});
  expect_rejected(with_n("drum.wall_grain_diameter = 1.0"), "drum.wall_grain_diameter",
                  {"only used with drum.wall = \"grains\""});
  // The wall's spring (k_g_wall, following k_g = 500) works on the lattice too.
  EXPECT_EQ(parse_scene(with_n("drum.wall = \"grains\""), "w.toml").force.k_g_wall, 500.0);
  // b < 1: the smallest grains are b (d_s - 0.2) = 0.553 at b = 0.6, so holes of 0.41 d_w must
  // stay below that: d_w < 0.553 / (sqrt 2 - 1) = 1.336 (2.0 let 19 grains through).
  const std::string small = "drum.wall = \"grains\"\nfill.b = 0.6\ndrum.wall_grain_diameter = ";
  expect_rejected(with_n(small + "2.0"), "drum.wall_grain_diameter",
                  {"allowed range [0.2, 1.336", "smallest grain, d = 0.553"});
  EXPECT_NO_THROW(parse_scene(with_n(small + "1.3")));
}

TEST(SceneFileRoundTrip, ParticleList) {
  Scene s = default_scene();
  s.fill.n.reset();
  s.fill.initial = InitialState::kParticleList;
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int i = 0; i < 200; ++i) {
    ParticleSpec p;
    // On a grid 1.5 apart, jittered: random positions would overlap (validation refuses it).
    p.r = {-3 + 1.5 * (i % 5) + 0.2 * u(rng), -3 + 1.5 * (i / 5 % 5) + 0.2 * u(rng),
           10 + 1.5 * (i / 25) + 0.2 * u(rng)};
    p.v = {u(rng), u(rng), u(rng)};
    p.w = {u(rng), u(rng), 1e-20 * u(rng)};
    p.diameter = 1.0 + 0.1 * u(rng);
    p.species = i % 3 == 0 ? kBig : kSmall;
    s.fill.particles.push_back(p);
  }
  ASSERT_NO_THROW(validate_scene(s));
  expect_round_trip(s);
}

TEST(SceneFileRoundTrip, FromFile) {
  Scene s = default_scene();
  s.fill.n.reset();
  s.fill.initial = InitialState::kFromFile;
  s.fill.from_file = "runs/a b/checkpoint-000123.gcp";
  expect_round_trip(s);
}

TEST(SceneFileRoundTrip, RandomDoubles) {
  // Random full-precision values in the valid ranges: any formatting shortcut shows up here.
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(0, 1);
  for (int i = 0; i < 300; ++i) {
    Scene s = default_scene();
    s.dt = 0.001 + 0.099 * u(rng);
    s.drum.omega = (u(rng) - 0.5) * std::pow(10.0, -6 + 8 * u(rng));
    s.drum.diameter = 30 + 20 * u(rng);
    s.force.k_n = std::pow(10.0, 8 * u(rng));
    s.force.gamma_s[kSmall][kBig] = s.force.gamma_s[kBig][kSmall] = 20 * u(rng);
    s.force.mu[kBig][kBig] = 10 * u(rng);
    s.output.sample_interval = std::pow(10.0, -10 + 20 * u(rng));
    s.fill.seed = rng();
    ASSERT_NO_THROW(validate_scene(s));
    expect_round_trip(s);
    if (HasFailure()) return;
  }
}

// ------------------------------------------------------------------ rejected input

TEST(SceneFileErrors, UnknownKeys) {
  expect_rejected(with_n("omgea = 1"), "omgea",
                  {"unknown key", "allowed keys at the top level", "drum", "neighbour"});
  expect_rejected(with_n("[neighbor]\nskin = 0.3"), "neighbor", {"did you mean \"neighbour\"?"});
  expect_rejected(with_n("[drum]\nomgea = 0.2"), "drum.omgea",
                  {"did you mean \"omega\"?",
                   "allowed keys in [drum]: diameter, length, omega, "
                   "periodic"});
  expect_rejected(with_n("[forces]\nmu = 0.5"), "forces.mu", {"mu_ss", "wall_friction"});
  expect_rejected("[[particles]]\nr = [0.0, 0.0, 5.0]\ncolour = \"red\"", "particles[0].colour",
                  {"allowed keys in [[particles]]: r, v, w, diameter, species"});
  expect_rejected(with_n("[output]\nsample_every = 1"), "output.sample_every", {"sample_interval"});
  // A key of another table is named with the table it belongs in (not "did you mean dt" for n).
  expect_rejected(with_n("omega = 0.2"), "omega", {"(it belongs in [drum]: drum.omega)"});
  expect_rejected("n = 100", "n", {"(it belongs in [fill]: fill.n)"});
  expect_rejected(with_n("sample_interval = 1.0"), "sample_interval",
                  {"(it belongs in [output]: output.sample_interval)"});
  expect_rejected(with_n("[drum]\ndt = 0.005"), "drum.dt",
                  {"(it belongs at the top level, before any [table]: dt)"});
  expect_rejected(with_n("fill.k_n = 10.0"), "fill.k_n", {"[forces]: forces.k_n"});
}

TEST(SceneFileErrors, WrongTypes) {
  expect_rejected(with_n("drum.omega = \"fast\""), "drum.omega",
                  {"drum.omega = \"fast\": must be a number, not a string"});
  expect_rejected("fill.n = 1000.0", "fill.n", {"must be an integer, not a float"});
  expect_rejected(with_n("threads = 2.5"), "threads", {"must be an integer"});
  expect_rejected(with_n("drum.periodic = 1"), "drum.periodic", {"must be true or false"});
  expect_rejected(with_n("name = 3"), "name", {"must be a string"});
  expect_rejected(with_n("drum = 3"), "drum", {"must be a table"});
  expect_rejected("particles = 3", "particles", {"must be an array of tables"});
  expect_rejected("particles = [1, 2]", "particles[0]", {"must be a table"});
  expect_rejected("[[particles]]\nr = [0.0, 0.0]", "particles[0].r",
                  {"an array of 3 numbers [x, y, z]"});
  expect_rejected("[[particles]]\nr = [0.0, \"a\", 1.0]", "particles[0].r",
                  {"array of 3 numbers [x, y, z]; component 2 is a string"});
  expect_rejected("[[particles]]\nr = [0.0, 0.0, 5.0]\nv = [1, 2, 3, 4]", "particles[0].v",
                  {"not an array of 4"});
  expect_rejected(with_n("fill.initial = 1"), "fill.initial", {"must be a string"});
  expect_rejected(with_n("fill.seed = 1.5"), "fill.seed", {"must be a non-negative integer"});
  expect_rejected(with_n("fill.seed = \"12x\""), "fill.seed", {"decimal integer"});
  expect_rejected(with_n("fill.initial = \"random\""), "fill.initial",
                  {"\"mixed\", \"presegregated\", \"particles\", \"file\""});
  expect_rejected("[[particles]]\nr = [0.0, 0.0, 5.0]\nspecies = \"medium\"",
                  "particles[0].species", {"must be \"small\" or \"big\""});
}

TEST(SceneFileErrors, NotFinite) {
  try {
    parse_scene("fill.n = 100\ndrum.omega = nan", "scene.toml");
    FAIL();
  } catch (const SceneError& e) {
    EXPECT_EQ(e.key(), "drum.omega");
    EXPECT_EQ(std::string(e.what()),
              "scene.toml: drum.omega = nan: must be a finite number (line 2)");
  }
  expect_rejected(with_n("dt = inf"), "dt", {"dt = inf: must be a finite number"});
  expect_rejected(with_n("[forces]\nk_n = -inf"), "forces.k_n", {"must be a finite number"});
  expect_rejected("[[particles]]\nr = [0.0, nan, 5.0]", "particles[0].r", {"finite"});
  expect_rejected("[[particles]]\nr = [0.0, 0.0, 5.0]\nv = [inf, 0, 0]", "particles[0].v",
                  {"finite"});
}

TEST(SceneFileErrors, Negative) {
  expect_rejected("fill.n = -5", "fill.n", {"fill.n = -5: allowed range [1, 50000000]"});
  expect_rejected(with_n("[forces]\ngamma_n = -1.0"), "forces.gamma_n", {"allowed range [0, inf)"});
  expect_rejected(with_n("[forces]\nk_g = -1"), "forces.k_g", {"allowed range [0, inf)"});
  expect_rejected(with_n("[forces]\ngamma_s_bb = -2"), "forces.gamma_s_bb", {"[0, inf)"});
  expect_rejected(with_n("threads = -1"), "threads", {"allowed range [0, 4096]"});
  expect_rejected(with_n("fill.seed = -1"), "fill.seed", {"[0, 18446744073709551615]"});
  expect_rejected(with_n("gravity = -5"), "gravity", {"[0, inf)"});
  expect_rejected(with_n("fill.initial_speed = -0.1"), "fill.initial_speed", {"[0, inf)"});
}

TEST(SceneFileErrors, OutOfRange) {
  expect_rejected("fill.rho = 0.9", "fill.rho",
                  {"scene.toml: fill.rho = 0.9: allowed range (0, 0.7]"});
  expect_rejected("fill.rho = 0", "fill.rho", {"(0, 0.7]"});
  expect_rejected(with_n("dt = 0.2"), "dt", {"dt = 0.2: allowed range (0, 0.1]"});
  expect_rejected(with_n("dt = 0"), "dt", {"(0, 0.1]"});
  expect_rejected(with_n("[forces]\nk_n = 0"), "forces.k_n", {"(0, inf)"});
  expect_rejected(with_n("[forces]\nmu_ss = 10.5"), "forces.mu_ss", {"[0, 10]"});
  expect_rejected(with_n("[forces]\nmu_wall_big = 11"), "forces.mu_wall_big", {"[0, 10]"});
  expect_rejected(with_n("[forces]\nu_reset = 0"), "forces.u_reset", {"(0, inf)"});
  expect_rejected(with_n("fill.b = 4.5"), "fill.b", {"(0, 4]"});
  expect_rejected(with_n("fill.b = 0"), "fill.b", {"(0, 4]"});
  expect_rejected(with_n("fill.big_fraction = 1.5"), "fill.big_fraction", {"[0, 1]"});
  expect_rejected(with_n("fill.blocks = 0"), "fill.blocks", {"allowed range [1, "});
  expect_rejected(with_n("revolutions = 0"), "revolutions", {"(0, inf)"});
  expect_rejected(with_n("neighbour.skin = 0.05"), "neighbour.skin", {"(0.05, 2]"});
  expect_rejected(with_n("neighbour.skin = 2.5"), "neighbour.skin", {"(0.05, 2]"});
  expect_rejected("fill.n = 60000000", "fill.n", {"[1, 50000000]"});
  expect_rejected(with_n("output.sample_interval = 0"), "output.sample_interval", {"(0, inf)"});
  expect_rejected(with_n("output.axial_bin = 200"), "output.axial_bin", {"at most L"});
  expect_rejected(with_n("output.radial_bin = 0"), "output.radial_bin", {"at most D/2"});
  // Once: 1e-8 wrapped the slice count's int to a negative number, read as a single slice.
  expect_rejected(with_n("output.axial_bin = 1e-8"), "output.axial_bin", {"[0.0012, 120]"});
  expect_rejected(with_n("output.radial_bin = 1e-8"), "output.radial_bin", {"[3e-04, 15]"});
  EXPECT_NO_THROW(parse_scene(with_n("output.axial_bin = 0.012\noutput.radial_bin = 0.003")));
  expect_rejected(with_n("output.checkpoint_interval = -1"), "output.checkpoint_interval");
  expect_rejected(with_n("output.checkpoints_kept = 0"), "output.checkpoints_kept", {"[1, 1000]"});
  expect_rejected(with_n("output.snapshot_every = -1"), "output.snapshot_every", {"[0, "});
  expect_rejected(with_n("output.snapshot_every = 3000000000"), "output.snapshot_every");
  expect_rejected(with_n("name = \"\""), "name", {"must not be empty"});
  expect_rejected(with_n("output.author = \"a\\tb\""), "output.author",
                  {"must not contain control characters"});
  expect_rejected(with_n("output.author = 3"), "output.author", {"must be a string"});
  expect_rejected(with_n("output.author = \"" + std::string(1025, 'a') + "\""), "output.author",
                  {"1025 bytes long; allowed: at most 1024"});
  EXPECT_NO_THROW(parse_scene(with_n("output.author = \"" + std::string(1024, 'a') + "\"")));
}

TEST(SceneFileRoundTrip, AuthorIsWrittenOnlyWhenSet) {
  // Scenes without an author keep the text they had before the key existed.
  EXPECT_EQ(scene_to_toml(default_scene()).find("author"), std::string::npos);
  const Scene s = parse_scene(with_n("output.author = \"A. Researcher\""), "a.toml");
  EXPECT_EQ(s.output.author, "A. Researcher");
  expect_round_trip(s);
}

TEST(SceneFileErrors, DrumTooSmall) {
  // 2 d_max + 1 = 5.04 for b = 1.8 (d_max = b d_s).
  expect_rejected(with_n("drum.diameter = 5"), "drum.diameter",
                  {"allowed range (5.04", "2 d_max + 1", "max(1, b) d_s"});
  expect_rejected(with_n("drum.length = 0"), "drum.length", {"d_max + 1"});
  // b < 1: the small grains are the largest, d_max = d_s, so 2 d_s + 1 = 3.245 (2 b d_s + 1
  // would be 2.12) and L > d_s + 1 = 2.122.
  expect_rejected(with_n("fill.b = 0.5\ndrum.diameter = 3"), "drum.diameter",
                  {"allowed range (3.2449", "2 d_max + 1"});
  expect_rejected(with_n("fill.b = 0.5\ndrum.length = 2"), "drum.length", {"(2.1224"});
  expect_rejected(with_n("drum.length = -10"), "drum.length");
  expect_rejected(with_n("drum.periodic = true\ndrum.length = 4"), "drum.length",
                  {"periodic", "skin"});
  // 3 (b d_s + skin) = 3 (2.0204 + 0.4) = 7.26: what the cell list needs (not 2, as once).
  expect_rejected(with_n("drum.periodic = true\ndrum.length = 7"), "drum.length",
                  {"allowed range [7.26", "3 (d_max + skin)"});
  EXPECT_NO_THROW(parse_scene("fill.n = 100\ndrum.periodic = true\ndrum.length = 7.3"));
}

// The largest value a rejection names ("at most X") must itself be accepted, and a little
// more rejected: the bound is the cell list's, not a guess.
double stated_maximum(std::string_view toml, std::string_view key) {
  try {
    parse_scene(toml);
  } catch (const SceneError& e) {
    EXPECT_EQ(e.key(), key) << e.what();
    const std::string what = e.what();
    EXPECT_NE(what.find("2^30"), std::string::npos) << what;
    const auto at = what.find("at most ");
    if (at == std::string::npos) return ADD_FAILURE() << what, 0.0;
    return std::stod(what.substr(at + 8));
  }
  ADD_FAILURE() << "accepted: " << toml;
  return 0;
}

std::string exactly(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

TEST(SceneFileErrors, AnAcceptedBinNeverGivesMoreThanTheBoundsBins) {
  // At radial_bin = D / 100000 exactly, ceil(D / bin) is 100001 for D = 30, 7, 14 or 60 (the
  // division rounds): accepted bins must give at most 100000 as the profiles count them.
  for (const double D : {7.0, 14.0, 30.0, 60.0, 33.3}) {
    for (const double f : {1.0, 1.0 + 1e-15, 1.0 - 1e-15}) {
      const double bin = D / 100'000 * f, w = 120.0 / 100'000 * f;
      Scene s;
      try {
        s = parse_scene(with_n("drum.diameter = " + exactly(D) + "\noutput.radial_bin = " +
                               exactly(bin) + "\noutput.axial_bin = " + exactly(w)));
      } catch (const SceneError&) {
        continue;  // refused: fine
      }
      EXPECT_LE(std::ceil(s.drum.diameter / s.output.radial_bin), 100'000) << D << " " << bin;
      EXPECT_LE(axial_slice_count(s.drum.length, s.output.axial_bin), 100'000) << w;
    }
  }
}

TEST(SceneFileErrors, DrumTooLargeForTheCellList) {
  for (const bool periodic : {false, true}) {
    // Wide slices: at the largest L the default 2.5 would be more than 100000 of them.
    const std::string base =
        with_n(std::string(periodic ? "drum.periodic = true\n" : "") + "output.axial_bin = 100\n");
    // Once an int overflow in the cell grid: L = 1e12 at D = 28.
    const double l_max = stated_maximum(base + "drum.length = 1e12", "drum.length");
    EXPECT_GT(l_max, 1e5);
    EXPECT_NO_THROW(parse_scene(base + "drum.length = " + exactly(l_max)));
    expect_rejected(base + "drum.length = " + exactly(l_max * 1.01), "drum.length",
                    {"drum.diameter = 30"});
  }
  const std::string short_drum = with_n("drum.length = 10\n");
  const double d_max = stated_maximum(short_drum + "drum.diameter = 1e9", "drum.diameter");
  EXPECT_GT(d_max, 1e3);
  EXPECT_NO_THROW(parse_scene(short_drum + "drum.diameter = " + exactly(d_max)));
  expect_rejected(short_drum + "drum.diameter = " + exactly(d_max * 1.01), "drum.diameter",
                  {"drum.length = 10"});
  // D and L both huge: no diameter the drum checks allow (above 2 d_max + 1 = 5.04) fits this
  // length, so the length is named, with the most it may be at that smallest diameter (the
  // message once gave "at most 1.21" for the diameter, below its own minimum).
  const std::string both = with_n("drum.diameter = 1e9\ndrum.length = 1e9\n");
  try {
    parse_scene(both);
    ADD_FAILURE() << "accepted";
  } catch (const SceneError& e) {
    EXPECT_EQ(e.key(), "drum.length") << e.what();
    const std::string what = e.what();
    const auto at = what.find("drum.length may be at most ");
    ASSERT_NE(at, std::string::npos) << what;
    const double l_max = std::stod(what.substr(at + 27));
    EXPECT_NO_THROW(
        parse_scene(with_n("drum.diameter = 5.05\ndrum.length = " + exactly(0.999 * l_max) +
                           "\noutput.axial_bin = " + exactly(l_max / 1000))));
    EXPECT_THROW(parse_scene(with_n("drum.diameter = 5.05\ndrum.length = " + exactly(1.01 * l_max) +
                                    "\noutput.axial_bin = " + exactly(l_max / 1000))),
                 SceneError);
  }
}

TEST(SceneFileErrors, ARunOfMoreStepsThanTheCounterHoldsNamesItsCause) {
  // 2 pi n_R / (|Omega| dt) steps must stay below 4e18. A vanishing Omega is named as Omega,
  // with the least |Omega| for the run's length; a huge run length as revolutions. grancyl run
  // once stepped forever at revolution 0.000 with Omega = 1e-300.
  expect_rejected(with_n("drum.omega = 1e-300\nrevolutions = 0.1"), "drum.omega",
                  {"one revolution would take 1.25664e+303 steps at dt = 0.005",
                   "allowed: |omega| above 3.1416e-17 for revolutions = 0.1"});
  // The bounds printed are rounded the safe way: they pass themselves.
  EXPECT_NO_THROW(parse_scene(with_n("drum.omega = -3.1416e-17\nrevolutions = 0.1")));
  expect_rejected(with_n("drum.omega = 3.14159e-17\nrevolutions = 0.1"), "drum.omega");
  expect_rejected(with_n("revolutions = 1e17"), "revolutions",
                  {"more than 4e18", "allowed range (0, 6.36619e+14)"});
  EXPECT_NO_THROW(parse_scene(with_n("revolutions = 6.36619e14")));
  expect_rejected(with_n("revolutions = 6.3662e14"), "revolutions");
}

TEST(SceneFileErrors, ABinSoFineItGivesOneSliceTooManySaysTheNumbers) {
  // At the bound itself (L / 100000), rounding can give 100001 slices: the message gives the
  // range as numbers (it said "a little above L / 100000").
  int refused = 0;
  for (const double D : {7.0, 14.0, 30.0, 60.0}) {
    const std::string text =
        with_n("drum.diameter = " + exactly(D) + "\noutput.radial_bin = " + exactly(D / 100'000));
    try {
      parse_scene(text);
    } catch (const SceneError& e) {
      ++refused;
      EXPECT_EQ(e.key(), "output.radial_bin");
      const std::string what = e.what();
      const auto at = what.find("allowed range (");
      ASSERT_NE(at, std::string::npos) << what;
      EXPECT_DOUBLE_EQ(std::stod(what.substr(at + 15)), D / 100'000) << what;
      EXPECT_NE(what.find(", " + exactly(D / 2).substr(0, 2)), std::string::npos) << what;
    }
  }
  EXPECT_GT(refused, 0);  // AnAcceptedBinNeverGivesMoreThanTheBoundsBins: 7, 14, 30, 60 are
}

TEST(SceneFileErrors, WhatAPeriodicDrumAcceptsTheCellListCanBuild) {
  // Two grains of one diameter d: validation and the neighbour list must agree on the
  // shortest period for every L around 3 (d + skin), not merely on one side of it.
  for (double d : {1.0, 2.0}) {
    const double cutoff = d + 0.4;
    int accepted = 0, rejected = 0;
    for (double f = 0.97; f < 1.03; f += 0.001) {
      Scene s = default_scene();
      s.drum.diameter = 12;
      s.drum.periodic = true;
      s.drum.length = 3 * cutoff * f;
      s.fill.initial = InitialState::kParticleList;
      s.fill.n.reset();
      s.fill.particles.resize(2);
      s.fill.particles[0].r = {-2, 0, 1};
      s.fill.particles[1].r = {2, 0, 1};
      for (auto& p : s.fill.particles) p.diameter = d;
      bool valid = true;
      try {
        validate_scene(s);
      } catch (const SceneError& e) {
        EXPECT_EQ(e.key(), "drum.length") << e.what();
        valid = false;
      }
      bool builds = true;
      try {
        Simulation sim(s);
      } catch (const std::invalid_argument&) {
        builds = false;
      }
      EXPECT_EQ(valid, builds) << "d = " << d << ", L = " << s.drum.length;
      (valid ? accepted : rejected) += 1;
    }
    EXPECT_GT(accepted, 0);
    EXPECT_GT(rejected, 0);
  }
}

TEST(SceneFileErrors, ParticlesThatCannotFit) {
  Scene probe = default_scene();
  const double capacity =
      0.62 * effective_drum_volume(probe.drum) / nominal_mean_volume(probe.fill);
  const auto too_many = static_cast<std::int64_t>(capacity) + 10;
  expect_rejected(
      "fill.n = " + std::to_string(too_many), "fill.n",
      {"cannot fit", "at most N = " + std::to_string(static_cast<std::int64_t>(capacity))});
  EXPECT_NO_THROW(
      parse_scene("fill.n = " + std::to_string(static_cast<std::int64_t>(capacity) - 10)));
  // rho in range (<= 0.7) but beyond what a lattice fill can place.
  expect_rejected("fill.rho = 0.65", "fill.rho", {"fill.rho = 0.65: the particles cannot fit"});
  expect_rejected("fill.rho = 1e-9", "fill.rho", {"gives N = 0 particles"});
  // A small drum cannot take the default count.
  expect_rejected("fill.n = 18800\ndrum.diameter = 10\ndrum.length = 20", "fill.n", {"cannot fit"});
}

TEST(SceneFileErrors, CountSource) {
  expect_rejected("fill.n = 100\nfill.rho = 0.3", "fill.rho", {"only one of fill.n and fill.rho"});
  expect_rejected("name = \"x\"", "fill.n", {"one of fill.n or fill.rho is required"});
  expect_rejected("fill.initial = \"presegregated\"", "fill.n", {"required"});
  expect_rejected("fill.initial = \"file\"", "fill.from_file", {"required"});
  expect_rejected("fill.n = 5\nfill.from_file = \"x.ckpt\"\nfill.initial = \"mixed\"",
                  "fill.from_file", {"use initial = \"file\""});
  expect_rejected("fill.rho = 0.3\nfill.from_file = \"x.ckpt\"", "fill.rho", {"not used"});
}

TEST(SceneFileErrors, OverlappingParticlesAreRefusedBeforeTheRun) {
  // Two grains overlapping by half their contact diameter or more abort the run as a blow-up
  // at its first step; validation passed them, and the blow-up's hint sent the user back to
  // `grancyl validate`.
  const auto at = [](double x, double z, double d = 1.0) {
    return "[[particles]]\nr = [" + std::to_string(x) + ", 0.0, " + std::to_string(z) +
           "]\ndiameter = " + std::to_string(d) + "\n";
  };
  expect_rejected(at(0, 5) + at(2, 5) + at(0, 5), "particles[2].r",
                  {"overlaps particles[0]", "100% of their contact diameter", "less than 50%"});
  expect_rejected(at(0, 5) + at(0, 5.49), "particles[1].r", {"51% of their contact"});
  EXPECT_NO_THROW(parse_scene(at(0, 5) + at(0, 5.51)));  // 49 %: a hard start, not a blow-up
  // Unequal sizes: the contact diameter is their mean, 1.5; 0.7 apart is 53 % deep.
  expect_rejected(at(0, 5, 1.0) + at(0.7, 5, 2.0), "particles[1].r", {"53.3333%"});
  // Across a periodic drum's seam, by the minimum image (0.2 and L - 0.2: 0.4 apart).
  const std::string ring = "drum.periodic = true\n";
  expect_rejected(ring + at(0, 0.2) + at(3, 60) + at(0, 119.8), "particles[2].r",
                  {"overlaps particles[0]"});
  EXPECT_NO_THROW(parse_scene(at(0, 1.0) + at(0, 119.0)));  // capped: 118 apart
  // A big grain among small ones (cells sized by the small: the big one searches farther) and
  // a small grain deep inside it, from either side of the list; a vanishing diameter (whose
  // cell index once overflowed) is no overlap at all.
  const std::string big = at(0, 60, 8.0);
  EXPECT_NO_THROW(parse_scene(big + at(0, 64.6) + at(-4.6, 60) + at(0, 55.4)));
  expect_rejected(big + at(0, 61.0), "particles[1].r", {"overlaps particles[0]", "77.7778%"});
  expect_rejected(at(0, 61.0) + big, "particles[1].r", {"overlaps particles[0]"});
  EXPECT_NO_THROW(
      parse_scene("[[particles]]\nr = [0.0, 0.0, 5.0]\ndiameter = 1e-300\n" + at(0, 7) + at(0, 9)));
  // Neighbouring cells in every direction, negative coordinates included.
  for (const auto& [dx, dy, dz] : std::vector<std::array<double, 3>>{{0.3, 0.0, 0.0},
                                                                     {-0.3, 0.0, 0.0},
                                                                     {0.0, 0.3, 0.0},
                                                                     {0.0, -0.3, 0.0},
                                                                     {0.0, 0.0, 0.3},
                                                                     {0.0, 0.0, -0.3},
                                                                     {0.2, -0.2, 0.2}}) {
    const std::string b = "[[particles]]\nr = [" + std::to_string(-4.95 + dx) + ", " +
                          std::to_string(-0.05 + dy) + ", " + std::to_string(5.0 + dz) + "]\n";
    expect_rejected("[[particles]]\nr = [-4.95, -0.05, 5.0]\n" + b, "particles[1].r",
                    {"overlaps particles[0]"});
  }
}

TEST(SceneFileErrors, BadParticleList) {
  const std::string ok = "[[particles]]\nr = [0.0, 0.0, 5.0]\n";
  expect_rejected(ok + "[[particles]]\nr = [14.5, 0.0, 5.0]\ndiameter = 1.2", "particles[1].r",
                  {"outside the drum", "D/2 - d/2 = 14.4"});
  expect_rejected(ok + "[[particles]]\nr = [10.5, 10.5, 5.0]", "particles[1].r",
                  {"distance from the axis 14.8492"});
  expect_rejected(ok + ok + "[[particles]]\nr = [0.0, 0.0, 120.0]", "particles[2].r",
                  {"z must lie in (d/2, L - d/2) = (0.5, 119.5)"});
  expect_rejected("[[particles]]\nr = [0.0, 0.0, -1.0]", "particles[0].r", {"(d/2, L - d/2)"});
  // A centre nearer a cap than d/2 overlaps it by more than half: as at the curved wall.
  expect_rejected("[[particles]]\nr = [0.0, 0.0, 0.5]", "particles[0].r", {"(d/2, L - d/2)"});
  expect_rejected("[[particles]]\nr = [0.0, 0.0, 118.5]\ndiameter = 3.0", "particles[0].r",
                  {"(1.5, 118.5)"});
  EXPECT_NO_THROW(parse_scene("[[particles]]\nr = [0.0, 0.0, 0.6]"));
  EXPECT_NO_THROW(parse_scene("drum.periodic = true\n[[particles]]\nr = [0.0, 0.0, -1.0]"));
  expect_rejected("[[particles]]\nr = [0.0, 0.0, 5.0]\ndiameter = 0", "particles[0].diameter",
                  {"(0, inf)"});
  // A grain wider than the drum fits nowhere: its diameter is named, not its position (which
  // read "must be below D/2 - d/2 = -5").
  expect_rejected("[[particles]]\nr = [0.0, 0.0, 5.0]\ndiameter = 40", "particles[0].diameter",
                  {"allowed range (0, 30)"});
  expect_rejected("drum.length = 12.0\n[[particles]]\nr = [0.0, 0.0, 5.0]\ndiameter = 13",
                  "particles[0].diameter", {"allowed range (0, 12)", "end caps"});
  EXPECT_NO_THROW(
      parse_scene("drum.periodic = true\ndrum.length = 70.0\n[[particles]]\nr = [0.0, 0.0, 5.0]\n"
                  "diameter = 20"));  // no caps: only D bounds it
  expect_rejected("[[particles]]\nv = [0.0, 0.0, 5.0]", "particles[0].r", {"required"});
  expect_rejected("fill.n = 5\n" + ok, "fill.n", {"not used with fill.initial = \"particles\""});
  expect_rejected("fill.initial = \"mixed\"\nfill.n = 5\n" + ok, "particles",
                  {"use initial = \"particles\""});
  expect_rejected("fill.initial = \"particles\"", "particles", {"at least one"});
  // Unused with a list, but only a warning (scene_warnings): runs stored before this check
  // must still load.
  EXPECT_NO_THROW(parse_scene("fill.big_fraction = 0.3\n" + ok));
}

TEST(SceneFileErrors, DrumThatDoesNotTurn) {
  // The run length is in revolutions: Omega = 0 would never end.
  expect_rejected(with_n("drum.omega = 0"), "drum.omega", {"must be non-zero", "revolutions"});
  expect_rejected(with_n("drum.omega = -0.0"), "drum.omega", {"must be non-zero"});
  EXPECT_NO_THROW(parse_scene(with_n("drum.omega = -0.2")));  // the other way round is fine
}

TEST(SceneFileErrors, PresegregatedStartNeedsASmallAndABigBlock) {
  // Blocks alternate small, big, ...: a single block would hold no big grain at all.
  const std::string preseg = "fill.initial = \"presegregated\"\nfill.n = 1000\n";
  expect_rejected(preseg + "fill.blocks = 1", "fill.blocks", {"allowed range [2, 59]"});
  expect_rejected(preseg + "fill.blocks = 60", "fill.blocks", {"allowed range [2, 59]"});
  EXPECT_NO_THROW(parse_scene(preseg + "fill.blocks = 2"));
  // L = 3.5 holds one block of b d_s = 2.02 only.
  expect_rejected("fill.initial = \"presegregated\"\nfill.n = 100\ndrum.length = 3.5",
                  "fill.blocks", {"at least 2 blocks", "drum.length = 3.5"});
  // A mixed start ignores blocks; any count of at least 1 is accepted.
  EXPECT_NO_THROW(parse_scene(with_n("fill.blocks = 1")));
  // b < 1: each block must hold a small grain (d_s = 1.122), not b d_s: L = 12 holds 10.
  expect_rejected(
      "fill.initial = \"presegregated\"\nfill.n = 100\nfill.b = 0.5\n"
      "drum.length = 12\nfill.blocks = 11",
      "fill.blocks", {"allowed range [2, 10]", "max(1, b) d_s"});
}

TEST(SceneFileErrors, IntegersPastInt32NameTheFieldsOwnRange) {
  // Read as 64-bit, so the message is the field's range, not int32's.
  expect_rejected(with_n("threads = 5000000000"), "threads",
                  {"threads = 5000000000: allowed range [0, 4096]"});
  expect_rejected(with_n("output.checkpoints_kept = 3000000000"), "output.checkpoints_kept",
                  {"= 3000000000: allowed range [1, 1000]"});
  expect_rejected(with_n("output.snapshot_every = 2147483648"), "output.snapshot_every",
                  {"= 2147483648: allowed range [0, 2147483647]"});
  expect_rejected(with_n("output.snapshot_every = -9000000000"), "output.snapshot_every",
                  {"= -9000000000: allowed range [0, 2147483647]"});
  expect_rejected("fill.initial = \"presegregated\"\nfill.n = 1000\nfill.blocks = 4294967298",
                  "fill.blocks", {"= 4294967298: allowed range [2, 59]"});
  expect_rejected(with_n("fill.blocks = 4294967298"), "fill.blocks",
                  {"allowed range [1, 2147483647]"});
}

TEST(SceneFileErrors, TooManyListedParticlesForTheDrum) {
  // 40 grains of diameter 2 in a drum of D = 6, L = 4 overfill it.
  std::string text = "drum.diameter = 6\ndrum.length = 4\n";
  for (int i = 0; i < 40; ++i) text += "[[particles]]\nr = [0.0, 0.0, 1.5]\ndiameter = 2.0\n";
  expect_rejected(text, "particles", {"cannot fit"});
}

TEST(SceneFileErrors, SyntaxErrorHasLocation) {
  try {
    parse_scene("fill.n = 10\ndt = = 3", "bad.toml");
    FAIL();
  } catch (const SceneError& e) {
    EXPECT_EQ(e.key(), "");
    EXPECT_EQ(std::string(e.what()).rfind("bad.toml:2:", 0), 0u) << e.what();
  }
  // Duplicate keys are a TOML error too.
  EXPECT_THROW(parse_scene("fill.n = 10\nfill.n = 20"), SceneError);
}

TEST(SceneFileErrors, MessagesCarryTheLine) {
  expect_rejected("fill.n = 10\n\n[forces]\nk_n = -1", "forces.k_n", {"(line 4)"});
  expect_rejected("[[particles]]\nr = [0.0, 0.0, 5.0]\n[[particles]]\nr = [0.0, 0.0, 500.0]",
                  "particles[1].r", {"(line 4)"});
}

// ------------------------------------------------------------------ validate_scene directly

TEST(SceneFileValidate, ProgrammaticScenes) {
  Scene s = default_scene();
  s.fill.rho = 0.9;
  s.fill.n.reset();
  expect_invalid(s, "fill.rho", {"fill.rho = 0.9: allowed range (0, 0.7]"});

  s = default_scene();
  s.force.gamma_s[kBig][kSmall] = 3.0;  // not symmetric: no file could say this
  expect_invalid(s, "forces.gamma_s_sb", {"symmetric"});

  s = default_scene();
  s.force.mu[kSmall][kBig] = 0.2;
  expect_invalid(s, "forces.mu_sb", {"symmetric"});

  s = default_scene();
  s.drum.omega = std::nan("");
  expect_invalid(s, "drum.omega", {"drum.omega = nan: must be a finite number"});

  s = default_scene();
  s.fill.n.reset();
  s.fill.initial = InitialState::kParticleList;
  ParticleSpec p;
  p.r = {0, 0, 5};
  p.species = static_cast<Species>(7);
  s.fill.particles = {p};
  expect_invalid(s, "particles[0].species", {"\"small\" or \"big\""});

  s = default_scene();
  s.name = "a\nb";
  expect_invalid(s, "name", {"control characters"});
}

TEST(SceneFileValidate, FroudeIsNotRestricted) {
  Scene s = default_scene();
  s.drum.omega = 5.0;  // Fr = 7.5: unphysical, but a warning elsewhere, not an error
  EXPECT_NO_THROW(validate_scene(s));
  s.drum.omega = -0.2;
  EXPECT_NO_THROW(validate_scene(s));
}

// ------------------------------------------------------------------ files

TEST(SceneFileLoad, MissingFile) {
  try {
    load_scene_file("/nonexistent/dir/scene.toml");
    FAIL();
  } catch (const SceneError& e) {
    EXPECT_EQ(e.key(), "");
    EXPECT_NE(std::string(e.what()).find("/nonexistent/dir/scene.toml"), std::string::npos);
  }
}

TEST(SceneFileLoad, ErrorsNameTheFile) {
  const fs::path dir = fresh_temp_dir("errors");
  write_file(dir / "scene.toml", "fill.rho = 0.9\n");
  try {
    load_scene_file(dir / "scene.toml");
    FAIL();
  } catch (const SceneError& e) {
    EXPECT_EQ(e.key(), "fill.rho");
    EXPECT_EQ(std::string(e.what()),
              (dir / "scene.toml").string() + ": fill.rho = 0.9: allowed range (0, 0.7] (line 1)");
  }
  fs::remove_all(dir);
}

TEST(SceneFileLoad, RelativeFromFileIsRelativeToTheSceneFile) {
  const fs::path dir = fresh_temp_dir("from-file");
  write_file(dir / "restart.toml", "[fill]\ninitial = \"file\"\nfrom_file = \"run/ckpt.gcp\"\n");
  write_file(dir / "absolute.toml", "[fill]\nfrom_file = \"/data/ckpt.gcp\"\n");
  EXPECT_EQ(fs::path(load_scene_file(dir / "restart.toml").fill.from_file),
            (dir / "run/ckpt.gcp").lexically_normal());
  EXPECT_EQ(load_scene_file(dir / "absolute.toml").fill.from_file, "/data/ckpt.gcp");
  // parse_scene has no file to be relative to and leaves the path alone.
  EXPECT_EQ(parse_scene("fill.from_file = \"run/ckpt.gcp\"").fill.from_file, "run/ckpt.gcp");
  fs::remove_all(dir);
}

}  // namespace
}  // namespace grancyl
