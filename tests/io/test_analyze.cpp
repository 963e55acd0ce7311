// `grancyl analyze`: measures recomputed from snapshot files and checkpoints equal the
// observables computed directly on the same configuration.
#include <cmath>
#include <limits>
#include <numbers>
#include <optional>
#include <sstream>

#include "grancyl/io/analyze.hpp"
#include "grancyl/io/checkpoint.hpp"
#include "grancyl/io/h5md.hpp"
#include "grancyl/io/timeseries.hpp"
#include "grancyl/observables.hpp"
#include "grancyl/scene_file.hpp"
#include "h5_surgery.hpp"
#include "io_test_helpers.hpp"
#include "sample_data.hpp"

namespace grancyl {
namespace {

using iotest::ScratchDir;

// A bed in the lower part of a D = 14, L = 12 drum, big grains at z < split, small above.
Frame banded_bed(double split, std::int64_t step) {
  Frame f;
  f.step = step;
  f.time = 0.01 * static_cast<double>(step);
  f.revolutions = 0.1 * static_cast<double>(step);
  std::uint32_t id = 0;
  for (double z = 0.75; z < 11.5; z += 1.1) {
    for (double x = -5.0; x <= 5.0; x += 1.1) {
      for (double y = -6.0; y <= -1.0; y += 1.1) {
        if (x * x + y * y > 6.0 * 6.0) continue;
        const bool big = z < split;
        f.id.push_back(id++);
        f.x.push_back(static_cast<float>(x));
        f.y.push_back(static_cast<float>(y));
        f.z.push_back(static_cast<float>(z));
        f.vx.push_back(0);
        f.vy.push_back(0);
        f.vz.push_back(0);
        f.diameter.push_back(big ? 2.0f : 1.0f);
        f.species.push_back(big ? kBig : kSmall);
      }
    }
  }
  return f;
}

// The frame's grains as a resting checkpoint state.
SimulationState state_of(const Frame& f) {
  SimulationState s;
  for (std::size_t i = 0; i < f.id.size(); ++i) {
    ParticleSpec spec;
    spec.r = {f.x[i], f.y[i], f.z[i]};
    spec.diameter = f.diameter[i];
    spec.species = static_cast<Species>(f.species[i]);
    s.particles.push_back(spec, f.id[i]);
  }
  return s;
}

struct Direct {
  double s_a, s_r;
  int bands;
  std::vector<double> axial, radial;
};

Direct direct(const Frame& f, double D, double L, double b, double slice = 2.5,
              double depth = 1.0) {
  const std::vector<double> x(f.x.begin(), f.x.end()), y(f.y.begin(), f.y.end()),
      z(f.z.begin(), f.z.end()), d(f.diameter.begin(), f.diameter.end());
  ConfigView v{x, y, z, d, f.species, D, L, b};
  Direct r{axial_segregation(v, slice), radial_segregation(v), 0, axial_profile(v, slice),
           radial_profile(v, depth)};
  r.bands = count_bands(r.axial, 2);
  return r;
}

TEST(Analyze, SnapshotFileGivesTheObservablesOfEachFrame) {
  ScratchDir dir;
  const Scene scene = iotest::sample_scene();  // D 14, L 12, b 2
  const Frame banded = banded_bed(6.0, 100), mixed = banded_bed(-1.0, 200);
  {
    io::H5mdWriter w(dir / "s.h5md", scene);
    w.write(banded);
    w.write(mixed);
  }
  const auto r = io::analyze_snapshot_file(dir / "s.h5md");
  EXPECT_EQ(r.kind, "h5md");
  EXPECT_EQ(r.particles, banded.id.size());
  EXPECT_EQ(r.b, 2.0);
  EXPECT_TRUE(r.warnings.empty());
  ASSERT_EQ(r.rows.size(), 2u);
  const Direct want = direct(banded, 14, 12, 2);
  EXPECT_EQ(r.rows[0].step, 100);
  EXPECT_DOUBLE_EQ(r.rows[0].revolutions, 10.0);
  EXPECT_EQ(r.rows[0].s_a, want.s_a);
  EXPECT_EQ(r.rows[0].s_r, want.s_r);
  EXPECT_EQ(r.rows[0].bands, want.bands);
  EXPECT_EQ(r.rows[0].axial_profile, want.axial);
  EXPECT_EQ(r.rows[0].radial_profile, want.radial);
  EXPECT_GT(r.rows[0].s_a, 0.9);  // fully separated halves
  EXPECT_EQ(r.rows[0].bands, 2);
  EXPECT_EQ(r.rows[1].s_a, direct(mixed, 14, 12, 2).s_a);

  std::ostringstream table, profiles;
  io::write_analysis_table(table, r);
  io::write_profiles_table(profiles, r, false);
  EXPECT_NE(table.str().find("step\ttime\trevolutions\ts_a\ts_r\tbands\n100\t"), std::string::npos)
      << table.str();
  EXPECT_EQ(profiles.str().substr(0, 4), "100\t");
}

TEST(Analyze, SubsetsAndMissingSizeRatioAreReported) {
  ScratchDir dir;
  io::H5mdOptions o;
  o.selection = io::Selection::strided_fraction(0.5);
  {
    io::H5mdWriter w(dir / "s.h5md", iotest::sample_scene(), o);
    w.write(banded_bed(6.0, 1));
  }
  const auto r = io::analyze_snapshot_file(dir / "s.h5md");
  ASSERT_FALSE(r.warnings.empty());
  EXPECT_NE(r.warnings[0].find("subset"), std::string::npos);
}

// A file without /parameters@size_ratio (another writer's): b is the ratio of the species'
// mean diameters (both size distributions are one shape scaled by b), and S_a weights with
// it; without species every grain is small and S_a, S_r read 0.
TEST(Analyze, AMissingSizeRatioComesFromTheMeanDiameters) {
  ScratchDir dir;
  Frame f = banded_bed(6.0, 1);
  for (std::size_t i = 0; i < f.diameter.size(); ++i)
    f.diameter[i] = f.species[i] == kBig ? 1.5f : 1.0f;
  {
    io::H5mdWriter w(dir / "s.h5md", iotest::sample_scene());  // writes size_ratio = 2
    w.write(f);
  }
  iotest::delete_attribute(dir / "s.h5md", "/parameters", "size_ratio");
  const auto r = io::analyze_snapshot_file(dir / "s.h5md");
  EXPECT_NEAR(r.b, 1.5, 1e-6);  // not the file's 2 (gone), nor the 1.8 assumed without sizes
  bool said = false;
  for (const auto& w : r.warnings)
    said = said || w.find("from mean diameters") != std::string::npos;
  EXPECT_TRUE(said);
  ASSERT_EQ(r.rows.size(), 1u);
  EXPECT_NEAR(r.rows[0].s_a, direct(f, 14, 12, 1.5).s_a, 1e-12);
  EXPECT_GT(std::abs(r.rows[0].s_a - direct(f, 14, 12, 2.0).s_a), 1e-3);  // b matters here

  iotest::delete_link(dir / "s.h5md", "/particles/all/species");
  const auto none = io::analyze_snapshot_file(dir / "s.h5md");
  bool no_species = false;
  for (const auto& w : none.warnings)
    no_species = no_species || w.find("no species in the file") != std::string::npos;
  EXPECT_TRUE(no_species);
  ASSERT_EQ(none.rows.size(), 1u);
  EXPECT_EQ(none.rows[0].s_a, 0);
  EXPECT_EQ(none.rows[0].s_r, 0);
}

TEST(Analyze, CheckpointGivesOneRow) {
  ScratchDir dir;
  Scene scene = iotest::sample_scene();
  const Frame f = banded_bed(4.0, 0);
  SimulationState s = state_of(f);
  s.step = 77;
  s.phase = 4 * std::numbers::pi;
  io::write_checkpoint(dir / "c.h5", s, scene, "");
  const auto r = io::analyze_snapshot_file(dir / "c.h5");
  EXPECT_EQ(r.kind, "checkpoint");
  ASSERT_EQ(r.rows.size(), 1u);
  EXPECT_EQ(r.rows[0].step, 77);
  EXPECT_DOUBLE_EQ(r.rows[0].revolutions, 2.0);
  EXPECT_EQ(r.rows[0].s_a, direct(f, 14, 12, 2).s_a);
  EXPECT_EQ(r.rows[0].bands, direct(f, 14, 12, 2).bands);
}

TEST(Analyze, PeriodicDrumCountsTheBandAcrossTheSeamOnce) {
  // Big grains at both ends (z < 2.5 and z > 10), small between: at end caps two short end
  // bands, round a periodic drum's ring one big band beside one small band.
  Frame f = banded_bed(-1.0, 5);
  for (std::size_t i = 0; i < f.id.size(); ++i) {
    const bool big = f.z[i] < 2.5f || f.z[i] > 10.0f;
    f.species[i] = big ? kBig : kSmall;
    f.diameter[i] = big ? 2.0f : 1.0f;
  }
  const Direct capped = direct(f, 14, 12, 2);
  const int ring = count_bands(capped.axial, 2, kBandThreshold, AxialEnds::periodic);
  EXPECT_EQ(ring, 2);
  EXPECT_NE(capped.bands, ring);
  ScratchDir dir;
  for (bool periodic : {false, true}) {
    const Scene scene = iotest::sample_scene(periodic);
    const auto name = std::string(periodic ? "p" : "c");
    {
      io::H5mdWriter w(dir / (name + ".h5md"), scene);
      w.write(f);
    }
    io::write_checkpoint(dir / (name + ".ckpt.h5"), state_of(f), scene, "");
    for (const auto& file : {name + ".h5md", name + ".ckpt.h5"}) {
      const auto r = io::analyze_snapshot_file(dir / file);
      EXPECT_EQ(r.periodic, periodic) << file;
      ASSERT_EQ(r.rows.size(), 1u);
      EXPECT_EQ(r.rows[0].bands, periodic ? ring : capped.bands) << file;
    }
  }
}

TEST(Analyze, BinsAreTheRunsOwnUnlessGiven) {
  // A scene with other bins than 2.5 and 1.0: analyze measures with the bins of the scene the
  // file stores (so S_a matches the run's time series), an option overrides them, and a file
  // without a stored scene gets the defaults.
  ScratchDir dir;
  Scene scene = iotest::sample_scene();
  scene.output.axial_bin = 1.5;
  scene.output.radial_bin = 0.5;
  scene.fill.n = 300;                  // a scene that validates, as a run's does
  const Frame f = banded_bed(4.0, 3);  // the interface inside a 2.5 slice, on a 1.5 one
  {
    io::H5mdWriter w(dir / "with.h5md", scene, {}, scene_to_toml(scene));
    w.write(f);
    io::H5mdWriter bare(dir / "bare.h5md", scene);
    bare.write(f);
    const Scene invalid = iotest::sample_scene();  // N = 18,800 cannot fit in D 14, L 12
    io::H5mdWriter bad(dir / "bad.h5md", invalid, {}, scene_to_toml(invalid));
    bad.write(f);
  }
  const Direct own = direct(f, 14, 12, 2, 1.5, 0.5), dflt = direct(f, 14, 12, 2);
  ASSERT_NE(own.s_a, dflt.s_a);  // the bins matter for this bed
  const auto with = io::analyze_snapshot_file(dir / "with.h5md");
  EXPECT_TRUE(with.warnings.empty());
  EXPECT_EQ(with.bins_from, "the file's scene");
  EXPECT_EQ(with.slice_width, 1.5);
  EXPECT_EQ(with.rows.at(0).s_a, own.s_a);
  EXPECT_EQ(with.rows.at(0).axial_profile, own.axial);
  EXPECT_EQ(with.rows.at(0).radial_profile, own.radial);
  const auto bare = io::analyze_snapshot_file(dir / "bare.h5md");
  EXPECT_EQ(bare.bins_from, "default");
  EXPECT_EQ(bare.rows.at(0).s_a, dflt.s_a);
  const auto bad = io::analyze_snapshot_file(dir / "bad.h5md");
  EXPECT_EQ(bad.bins_from, "default");
  ASSERT_EQ(bad.warnings.size(), 1u);
  EXPECT_NE(bad.warnings[0].find("does not parse"), std::string::npos) << bad.warnings[0];
  io::AnalysisOptions o;
  o.slice_width = 2.5;
  const auto given = io::analyze_snapshot_file(dir / "with.h5md", o);
  EXPECT_EQ(given.bins_from, "option");
  EXPECT_EQ(given.rows.at(0).s_a, dflt.s_a);
  EXPECT_EQ(given.rows.at(0).radial_profile, own.radial);  // the depth bin still the scene's
  o.slice_width = 0.0;
  EXPECT_THROW(io::analyze_snapshot_file(dir / "with.h5md", o), std::invalid_argument);
  std::ostringstream table;
  io::write_analysis_table(table, with);
  EXPECT_NE(table.str().find("# bins\taxial 1.5\tradial 0.5\t(the file's scene)\n"),
            std::string::npos)
      << table.str();
}

TEST(Analyze, NonFiniteCoordinatesAndTinyBinsAreClearErrors) {
  // A NaN coordinate has no slice (its int cast is undefined behaviour), and a slice width of
  // 1e-8 once wrapped the slice count's int: both are refused by name.
  ScratchDir dir;
  const Scene scene = iotest::sample_scene();
  Frame f = banded_bed(4.0, 3);
  {
    io::H5mdWriter w(dir / "ok.h5md", scene);
    w.write(f);
    f.y[7] = std::numeric_limits<float>::quiet_NaN();
    io::H5mdWriter bad(dir / "nan.h5md", scene);
    bad.write(banded_bed(4.0, 2));
    bad.write(f);
  }
  try {
    io::analyze_snapshot_file(dir / "nan.h5md");
    ADD_FAILURE() << "a NaN position was accepted";
  } catch (const io::FileFormatError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("/particles/all/position"), std::string::npos) << what;
    EXPECT_NE(what.find("frame 1"), std::string::npos) << what;
    EXPECT_NE(what.find("not a finite number"), std::string::npos) << what;
  }
  io::AnalysisOptions o;
  o.slice_width = 1e-8;
  EXPECT_THROW(io::analyze_snapshot_file(dir / "ok.h5md", o), std::invalid_argument);
  o.slice_width = 12.0 / 100'000;  // the bound itself is allowed
  EXPECT_NO_THROW(io::analyze_snapshot_file(dir / "ok.h5md", o));
  o.slice_width.reset();
  o.depth_bin = 1e-8;
  EXPECT_THROW(io::analyze_snapshot_file(dir / "ok.h5md", o), std::invalid_argument);
}

TEST(Analyze, BinsOutsideTheScenesRangesAreNamedWithTheirValues) {
  // Once "AnalysisOptions.depth_bin = 0.000000 gives more than 100000 bins ...", and a slice
  // wider than the drum, which the scene file refuses (axial_bin <= L), was taken.
  ScratchDir dir;
  {
    io::H5mdWriter w(dir / "ok.h5md", iotest::sample_scene());  // D 14, L 12
    w.write(banded_bed(4.0, 3));
  }
  const auto error_of = [&](std::optional<double> slice, std::optional<double> depth) {
    io::AnalysisOptions o;
    o.slice_width = slice;
    o.depth_bin = depth;
    try {
      io::analyze_snapshot_file(dir / "ok.h5md", o);
    } catch (const io::BinError& e) {
      EXPECT_EQ(e.axial, slice.has_value());
      EXPECT_EQ(e.value, slice ? *slice : *depth);
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_EQ(error_of(std::nullopt, 1e-9),
            "radial bin 1e-09: gives more than 100000 bins across D = 14; allowed range "
            "[0.00014, 7]");
  EXPECT_EQ(error_of(100.0, std::nullopt),
            "axial bin 100: wider than the drum (L = 12); allowed range [0.00012, 12]");
  EXPECT_EQ(error_of(std::nullopt, 7.5),
            "radial bin 7.5: more than half the drum's diameter (D = 14); allowed range "
            "[0.00014, 7]");
  EXPECT_EQ(error_of(0.0, std::nullopt), "axial bin 0: must be a length > 0");
  EXPECT_EQ(error_of(12.0, std::nullopt), "accepted");  // the upper bounds themselves
  EXPECT_EQ(error_of(std::nullopt, 7.0), "accepted");
}

TEST(Analyze, ForeignFilesAreClearErrors) {
  ScratchDir dir;
  iotest::write_text(dir / "x.txt", "plain text");
  EXPECT_THROW(io::analyze_snapshot_file(dir / "x.txt"), io::FileFormatError);
  {
    io::TimeSeriesWriter w(dir / "ts.h5", 4, 4);
    w.append(iotest::synthetic_sample(0));
  }
  EXPECT_THROW(io::analyze_snapshot_file(dir / "ts.h5"), io::FileFormatError);
  EXPECT_THROW(io::analyze_snapshot_file(dir / "missing.h5md"), io::FileFormatError);
}

}  // namespace
}  // namespace grancyl
