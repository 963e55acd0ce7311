// Unit tests of grancyld's domain code: names, the state machine, artifacts, frame
// downsampling, scene conversion and the registry.
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <thread>

#include "artifacts.hpp"
#include "config.hpp"
#include "errors.hpp"
#include "frame_filter.hpp"
#include "frame_parts.hpp"
#include "ids.hpp"
#include "paging.hpp"
#include "proto_convert.hpp"
#include "run_manager.hpp"
#include "run_registry.hpp"
#include "run_state.hpp"
#include "scene_convert.hpp"

namespace gs = grancyl::server;
namespace v1 = grancyl::v1;
namespace fs = std::filesystem;

namespace {

struct TmpDir {
  TmpDir() {
    std::string t = (fs::temp_directory_path() / "grancyld-unit-XXXXXX").string();
    if (!::mkdtemp(t.data())) throw std::runtime_error("mkdtemp");
    path = t;
  }
  ~TmpDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
  fs::path path;
};

void write(const fs::path& p, const std::string& text) {
  fs::create_directories(p.parent_path());
  std::ofstream(p, std::ios::binary) << text;
}

}  // namespace

TEST(Ids, RunIds) {
  EXPECT_FALSE(gs::check_run_id("a"));
  EXPECT_FALSE(gs::check_run_id("table1-a-3f9a"));
  EXPECT_FALSE(gs::check_run_id(std::string(64, 'x')));
  EXPECT_TRUE(gs::check_run_id(""));
  EXPECT_TRUE(gs::check_run_id(std::string(65, 'x')));
  EXPECT_TRUE(gs::check_run_id("A"));
  EXPECT_TRUE(gs::check_run_id("a_b"));
  EXPECT_TRUE(gs::check_run_id("../a"));
  EXPECT_TRUE(gs::check_run_id("a/b"));
  const std::string id = gs::make_run_id("Table I: top row!");
  EXPECT_FALSE(gs::check_run_id(id)) << id;
  EXPECT_EQ(id.rfind("table-i-top-row-", 0), 0u) << id;
  EXPECT_FALSE(gs::check_run_id(gs::make_run_id("")));
  EXPECT_FALSE(gs::check_run_id(gs::make_run_id(std::string(200, 'q'))));
}

TEST(Ids, ArtifactNames) {
  EXPECT_FALSE(gs::check_artifact_name("scene.toml"));
  EXPECT_FALSE(gs::check_artifact_name("checkpoints/ckpt-000100.h5"));
  for (const char* bad :
       {"", "/etc/passwd", "..", "../x", "a/../b", "a//b", "a/", "./a", "a b", "a\\b"})
    EXPECT_TRUE(gs::check_artifact_name(bad)) << bad;
}

TEST(RunStateMachine, Commands) {
  using gs::Command;
  using gs::RunState;
  EXPECT_FALSE(gs::check_command(RunState::kSubmitted, Command::kStart));
  EXPECT_TRUE(gs::check_command(RunState::kQueued, Command::kStart));
  EXPECT_TRUE(gs::check_command(RunState::kFinished, Command::kStart));
  EXPECT_FALSE(gs::check_command(RunState::kRunning, Command::kPause));
  EXPECT_FALSE(gs::check_command(RunState::kQueued, Command::kPause));
  EXPECT_TRUE(gs::check_command(RunState::kPaused, Command::kPause));
  EXPECT_FALSE(gs::check_command(RunState::kPaused, Command::kResume));
  EXPECT_FALSE(gs::check_command(RunState::kInterrupted, Command::kResume));
  EXPECT_TRUE(gs::check_command(RunState::kRunning, Command::kResume));
  EXPECT_FALSE(gs::check_command(RunState::kRunning, Command::kCheckpoint));
  EXPECT_TRUE(gs::check_command(RunState::kPaused, Command::kCheckpoint));
  for (RunState s : {RunState::kFinished, RunState::kCancelled, RunState::kFailed}) {
    EXPECT_TRUE(gs::is_terminal(s));
    for (Command c : {Command::kStart, Command::kPause, Command::kResume, Command::kCheckpoint,
                      Command::kCancel, Command::kSteer})
      EXPECT_TRUE(gs::check_command(s, c));
  }
  EXPECT_EQ(gs::state_after_restart(RunState::kRunning), RunState::kQueued);
  EXPECT_EQ(gs::state_after_restart(RunState::kInterrupted), RunState::kQueued);
  EXPECT_EQ(gs::state_after_restart(RunState::kQueued), RunState::kQueued);
  EXPECT_EQ(gs::state_after_restart(RunState::kPausing), RunState::kPaused);
  EXPECT_EQ(gs::state_after_restart(RunState::kPaused), RunState::kPaused);
  EXPECT_EQ(gs::state_after_restart(RunState::kSubmitted), RunState::kSubmitted);
  EXPECT_EQ(gs::state_after_restart(RunState::kFinished), RunState::kFinished);
}

TEST(Artifacts, ListStatAndRead) {
  TmpDir tmp;
  const fs::path run = tmp.path / "runs" / "r1";
  write(run / "scene.toml", "name = \"x\"\n");
  write(run / "checkpoints" / "ckpt-1.h5", std::string(1000, 'c'));
  write(run / "timeseries.h5", "ts");
  write(run / "ckpt.h5.tmp", "partial");
  write(tmp.path / "secret", "outside");
  fs::create_symlink(tmp.path / "secret", run / "link");

  const auto list = gs::list_artifacts(run);
  ASSERT_EQ(list.size(), 3u);
  EXPECT_EQ(list[0].name, "checkpoints/ckpt-1.h5");
  EXPECT_EQ(list[0].type, gs::ArtifactType::kCheckpoint);
  EXPECT_EQ(list[0].size, 1000);
  EXPECT_EQ(list[1].name, "scene.toml");
  EXPECT_EQ(list[1].type, gs::ArtifactType::kScene);
  EXPECT_EQ(list[2].type, gs::ArtifactType::kTimeSeries);

  EXPECT_EQ(gs::ArtifactReader(run, "checkpoints/ckpt-1.h5").read(990, 100), std::string(10, 'c'));
  EXPECT_EQ(gs::ArtifactReader(run, "scene.toml").read(0, 4), "name");
  for (const bool open : {false, true}) {
    auto code = [&](const std::string& name) {
      try {
        if (open)
          gs::ArtifactReader reader(run, name);
        else
          gs::stat_artifact(run, name);
      } catch (const gs::ServiceError& e) {
        return e.code();
      }
      return gs::ErrorCode::kInternal;
    };
    EXPECT_EQ(code("../../secret"), gs::ErrorCode::kInvalidArgument);
    EXPECT_EQ(code("link"), gs::ErrorCode::kNotFound);  // links are never followed
    EXPECT_EQ(code("missing"), gs::ErrorCode::kNotFound);
    EXPECT_EQ(code("checkpoints"), gs::ErrorCode::kNotFound);  // a directory
  }
  {
    // A file replaced by rename while it is read (snapshots.h5.xmf) is still read as the
    // version opened, under its etag; one written in place shows a new etag.
    const gs::ArtifactReader reader(run, "scene.toml");
    const std::string etag = reader.info().etag;
    EXPECT_EQ(etag, gs::stat_artifact(run, "scene.toml").etag);
    write(run / "scene.toml.new", "other = 1\n");
    fs::rename(run / "scene.toml.new", run / "scene.toml");
    EXPECT_EQ(reader.read(0, 100), "name = \"x\"\n");
    EXPECT_EQ(reader.current_etag(), etag);
    const gs::ArtifactReader live(run, "timeseries.h5");
    std::this_thread::sleep_for(std::chrono::milliseconds(20));  // a later mtime
    std::ofstream(run / "timeseries.h5", std::ios::app) << "more";
    EXPECT_NE(live.current_etag(), live.info().etag);
    EXPECT_EQ(live.read(0, 100), "tsmore");
  }

  EXPECT_EQ(gs::artifact_name_of(run, run / "checkpoints" / "ckpt-1.h5"), "checkpoints/ckpt-1.h5");
  EXPECT_EQ(gs::artifact_name_of(run, "checkpoints/ckpt-1.h5"), "checkpoints/ckpt-1.h5");
  EXPECT_EQ(gs::artifact_name_of(run, tmp.path / "secret"), "");
}

namespace {

grancyl::Frame lattice_frame(int nx, int ny, int nz) {
  grancyl::Frame f;
  std::uint32_t id = 0;
  for (int i = 0; i < nx; ++i)
    for (int j = 0; j < ny; ++j)
      for (int k = 0; k < nz; ++k) {
        const float x = -4.0f + static_cast<float>(i), y = -4.0f + static_cast<float>(j);
        if (std::hypot(x, y) > 4.0f) continue;
        f.id.push_back(id * 7 + 3);  // ids need not be dense
        f.x.push_back(x);
        f.y.push_back(y);
        f.z.push_back(0.5f + static_cast<float>(k));
        f.vx.push_back(0);
        f.vy.push_back(0);
        f.vz.push_back(0);
        f.diameter.push_back(1.0f);
        f.species.push_back(static_cast<std::uint8_t>(id % 2));
        ++id;
      }
  return f;
}

}  // namespace

TEST(FrameFilter, FractionIsStableAndProportional) {
  int kept = 0;
  for (std::uint32_t id = 0; id < 100000; ++id) kept += gs::keep_by_fraction(id, 0.25);
  EXPECT_NEAR(kept / 100000.0, 0.25, 0.01);
  // Proportional within any run of ids too (a hash of the id, not id < fraction N): every
  // block of 1,000 ids keeps 0.25 within 4 binomial sigma (0.055).
  for (std::uint32_t block = 0; block < 100; ++block) {
    int in_block = 0;
    for (std::uint32_t id = 1000 * block; id < 1000 * (block + 1); ++id)
      in_block += gs::keep_by_fraction(id, 0.25);
    EXPECT_NEAR(in_block / 1000.0, 0.25, 0.055) << "ids from " << 1000 * block;
  }
  for (std::uint32_t id = 0; id < 1000; ++id) {
    if (gs::keep_by_fraction(id, 0.1)) {
      EXPECT_TRUE(gs::keep_by_fraction(id, 0.3));  // nested
    }
    EXPECT_TRUE(gs::keep_by_fraction(id, 1.0));
  }
}

TEST(FrameFilter, SelectionAndVisibility) {
  // A lower half-filled drum: y <= 0, nine axial layers.
  grancyl::Frame f = lattice_frame(9, 5, 9);
  const std::size_t n = f.id.size();
  gs::FrameSelection sel;
  EXPECT_EQ(gs::select_particles(f, sel, {}).size(), n);
  sel.species = {1};
  const auto bigs = gs::select_particles(f, sel, {});
  for (auto i : bigs) EXPECT_EQ(f.species[i], 1);
  EXPECT_EQ(bigs.size(),
            static_cast<std::size_t>(std::count(f.species.begin(), f.species.end(), 1)));
  EXPECT_GT(bigs.size(), 0u);
  sel = {};
  sel.slab = std::make_pair(3.0, 5.0);
  const auto in_slab = gs::select_particles(f, sel, {});
  for (auto i : in_slab) {
    EXPECT_GE(f.z[i], 3.0f);
    EXPECT_LE(f.z[i], 5.0f);
  }
  EXPECT_EQ(in_slab.size(), static_cast<std::size_t>(std::count_if(
                                f.z.begin(), f.z.end(), [](float z) { return z >= 3 && z <= 5; })));
  EXPECT_GT(in_slab.size(), 0u);
  sel = {};
  sel.ids = {f.id[5], f.id[0]};
  EXPECT_EQ(gs::select_particles(f, sel, {}), (std::vector<std::uint32_t>{0, 5}));

  // Visible: the top layer, the outer shell and the end layers; an inner core is hidden.
  const std::vector<bool> vis = gs::visible_particles(f, {false});
  std::size_t hidden = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const bool top = f.y[i] == 0.0f;
    const bool end = f.z[i] < 1.0f || f.z[i] > 8.0f;
    if (top || end) {
      EXPECT_TRUE(vis[i]) << i;
    }
    if (!vis[i]) {
      ++hidden;
      EXPECT_LT(std::hypot(f.x[i], f.y[i]), 3.5f);
    }
  }
  EXPECT_GT(hidden, 0u);
  // Periodic drums have no end caps to see.
  const std::vector<bool> vis_p = gs::visible_particles(f, {true});
  std::size_t hidden_p = 0;
  for (bool v : vis_p) hidden_p += !v;
  EXPECT_GT(hidden_p, hidden);
}

TEST(FrameFilter, QuantisationAndDigest) {
  grancyl::Frame f = lattice_frame(9, 9, 3);
  f.x[3] = 3.14159f;
  std::vector<std::uint32_t> idx(f.id.size());
  for (std::size_t i = 0; i < idx.size(); ++i) idx[i] = static_cast<std::uint32_t>(i);
  const gs::QuantisedPositions q = gs::quantise_positions(f, idx);
  ASSERT_EQ(q.xyz.size(), 3 * idx.size());
  const std::vector<float>* axes[3] = {&f.x, &f.y, &f.z};
  for (std::size_t k = 0; k < idx.size(); ++k)
    for (int a = 0; a < 3; ++a)
      EXPECT_NEAR(q.origin[a] + q.xyz[3 * k + a] * q.scale[a], (*axes[a])[k],
                  0.5 * q.scale[a] + 1e-6);

  const std::string d = gs::frame_digest(f);
  EXPECT_EQ(d.size(), 64u);
  grancyl::Frame g = f;  // order does not matter, content does
  std::swap(g.id[0], g.id[1]);
  std::swap(g.x[0], g.x[1]);
  std::swap(g.y[0], g.y[1]);
  std::swap(g.z[0], g.z[1]);
  std::swap(g.species[0], g.species[1]);
  EXPECT_EQ(gs::frame_digest(g), d);
  g.vx[7] = std::nextafter(g.vx[7], 1.0f);
  EXPECT_NE(gs::frame_digest(g), d);
}

TEST(SceneConvert, StructuredOverlaysToml) {
  TmpDir tmp;
  grancyl::v1::SubmitRunRequest req;
  req.set_scene_toml("name = \"t\"\n[drum]\ndiameter = 12.0\nlength = 8.0\n[fill]\nn = 100\n");
  auto* c = req.mutable_scene();
  c->set_revolutions(0.75);
  c->mutable_drum()->set_omega(0.3);
  c->mutable_force()->mutable_gamma_s()->set_small_big(4.0);
  c->mutable_force()->mutable_mu_wall()->set_big(0.25);
  c->mutable_fill()->set_seed(99);
  c->mutable_output()->set_author("A. Researcher");
  const grancyl::Scene s = gs::scene_from_request(req, tmp.path);
  EXPECT_EQ(s.name, "t");
  EXPECT_EQ(s.drum.diameter, 12.0);
  EXPECT_EQ(s.drum.omega, 0.3);
  EXPECT_EQ(s.revolutions, 0.75);
  EXPECT_EQ(s.force.gamma_s[0][1], 4.0);
  EXPECT_EQ(s.force.gamma_s[1][0], 4.0);
  EXPECT_EQ(s.force.mu_wall[1], 0.25);
  EXPECT_EQ(s.fill.n.value_or(0), 100);
  EXPECT_EQ(s.fill.seed, 99u);
  EXPECT_EQ(s.output.author, "A. Researcher");
  EXPECT_EQ(s.drum.wall, grancyl::WallKind::kImage);

  // The wall of fixed grains, by name.
  c->mutable_drum()->set_wall("grains");
  c->mutable_drum()->set_wall_grain_diameter(0.9);
  const grancyl::Scene w = gs::scene_from_request(req, tmp.path);
  EXPECT_EQ(w.drum.wall, grancyl::WallKind::kGrains);
  EXPECT_EQ(w.drum.wall_grain_diameter, 0.9);
  c->mutable_drum()->clear_wall();
  c->mutable_drum()->clear_wall_grain_diameter();

  // rho given in the structured part replaces the TOML's n.
  c->mutable_fill()->set_rho(0.3);
  const grancyl::Scene r = gs::scene_from_request(req, tmp.path);
  EXPECT_FALSE(r.fill.n.has_value());
  EXPECT_EQ(r.fill.rho.value_or(0), 0.3);
}

TEST(SceneConvert, DependentDefaultsFollowAsInSceneFiles) {
  // The same settings as structured fields and as a scene file must give the same forces:
  // k_g_wall follows k_g, mu follows gamma_s, the wall's gamma_s / mu follow the pairs'.
  TmpDir tmp;
  const auto forces_of = [&](const grancyl::v1::SubmitRunRequest& req) {
    return gs::scene_from_request(req, tmp.path).force;
  };
  grancyl::v1::SubmitRunRequest structured;
  auto* f = structured.mutable_scene()->mutable_force();
  f->set_k_g(0);
  f->mutable_gamma_s()->set_small_small(4.0);
  f->mutable_mu()->set_big_big(0.3);
  f->mutable_gamma_s_wall()->set_big(7.0);
  grancyl::v1::SubmitRunRequest toml;
  toml.set_scene_toml(
      "fill.n = 1000\n[forces]\nk_g = 0.0\ngamma_s_ss = 4.0\nmu_bb = 0.3\ngamma_s_wall_big = "
      "7.0\n");
  const grancyl::ForceParams a = forces_of(structured), b = forces_of(toml);
  EXPECT_EQ(a.k_g_wall, 0.0);  // not the default's 500
  EXPECT_EQ(a.k_g_wall, b.k_g_wall);
  for (int i = 0; i < 2; ++i) {
    for (int j = 0; j < 2; ++j) {
      EXPECT_EQ(a.gamma_s[i][j], b.gamma_s[i][j]) << i << j;
      EXPECT_EQ(a.mu[i][j], b.mu[i][j]) << i << j;
    }
    EXPECT_EQ(a.gamma_s_wall[i], b.gamma_s_wall[i]) << i;
    EXPECT_EQ(a.mu_wall[i], b.mu_wall[i]) << i;
  }
  EXPECT_DOUBLE_EQ(a.mu[0][0], 0.2);  // 0.5 * 4 / 10, the largest gamma_s (bb) being 10
  EXPECT_EQ(a.mu_wall[0], a.mu[0][0]);
  EXPECT_EQ(a.mu_wall[1], 0.3);
  EXPECT_EQ(a.gamma_s_wall[0], 4.0);
  EXPECT_EQ(a.gamma_s_wall[1], 7.0);
  // A wall value given explicitly stays, whatever the pair values do ...
  f->set_k_g_wall(250);
  EXPECT_EQ(forces_of(structured).k_g_wall, 250.0);
  // ... also when the TOML part gave it: the overlay changes k_g and gamma_s only.
  grancyl::v1::SubmitRunRequest over;
  over.set_scene_toml(
      "fill.n = 1000\n[forces]\nk_g_wall = 300.0\nmu_ss = 0.25\nmu_wall_small = 0.4\n");
  over.mutable_scene()->mutable_force()->set_k_g(100);
  over.mutable_scene()->mutable_force()->mutable_gamma_s()->set_small_small(4.0);
  const grancyl::ForceParams kept = forces_of(over);
  EXPECT_EQ(kept.k_g, 100.0);
  EXPECT_EQ(kept.k_g_wall, 300.0);
  EXPECT_EQ(kept.mu[0][0], 0.25);
  EXPECT_EQ(kept.mu_wall[0], 0.4);
  EXPECT_EQ(kept.gamma_s_wall[0], 4.0);  // this one followed gamma_s_ss in the TOML part
}

TEST(SceneConvert, ErrorsNameTheField) {
  TmpDir tmp;
  auto message = [&](const grancyl::v1::SubmitRunRequest& req) {
    try {
      gs::scene_from_request(req, tmp.path);
    } catch (const gs::ServiceError& e) {
      EXPECT_EQ(e.code(), gs::ErrorCode::kInvalidArgument);
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  grancyl::v1::SubmitRunRequest req;
  req.mutable_scene()->mutable_fill()->set_n(100);
  req.mutable_scene()->set_dt(0.5);
  EXPECT_EQ(message(req).rfind("scene.dt", 0), 0u) << message(req);
  req.mutable_scene()->clear_dt();
  req.mutable_scene()->mutable_force()->mutable_gamma_s()->set_big_big(-2);
  EXPECT_EQ(message(req).rfind("scene.force.gamma_s.big_big", 0), 0u) << message(req);
  EXPECT_NE(message(req).find("range"), std::string::npos) << message(req);

  req.mutable_scene()->clear_force();
  req.mutable_scene()->mutable_drum()->set_wall("bumpy");
  EXPECT_EQ(message(req).rfind("scene.drum.wall", 0), 0u) << message(req);
  req.mutable_scene()->mutable_drum()->clear_wall();
  req.mutable_scene()->mutable_drum()->set_wall_grain_diameter(1.0);
  EXPECT_EQ(message(req).rfind("scene.drum.wall_grain_diameter", 0), 0u) << message(req);
  req.mutable_scene()->mutable_drum()->set_wall("grains");
  req.mutable_scene()->mutable_drum()->set_wall_grain_diameter(3.0);
  EXPECT_EQ(message(req).rfind("scene.drum.wall_grain_diameter", 0), 0u) << message(req);
  EXPECT_NE(message(req).find("holes"), std::string::npos) << message(req);
  req.mutable_scene()->clear_drum();
  req.mutable_scene()->mutable_output()->set_author("line\nbreak");
  EXPECT_EQ(message(req).rfind("scene.output.author", 0), 0u) << message(req);
  req.mutable_scene()->clear_output();

  grancyl::v1::SubmitRunRequest toml;
  toml.set_scene_toml("[drum]\nomgea = 1\n");
  EXPECT_NE(message(toml).find("drum.omgea"), std::string::npos) << message(toml);

  EXPECT_EQ(gs::proto_field_of_scene_key("forces.mu_wall_small"), "scene.force.mu_wall.small");
  EXPECT_EQ(gs::proto_field_of_scene_key("forces.k_n"), "scene.force.k_n");
  EXPECT_EQ(gs::proto_field_of_scene_key("particles[2].r"), "scene.fill.particles[2].r");
  EXPECT_EQ(gs::proto_field_of_scene_key("output.axial_bin"), "scene.output.axial_bin");
}

TEST(SceneConvert, FromFileMustBeAnArtifactOfThisServer) {
  TmpDir tmp;
  write(tmp.path / "src" / "snapshots" / "snap-1.h5", "x");
  grancyl::v1::SubmitRunRequest req;
  req.mutable_scene()->mutable_fill()->set_from_file("src/snapshots/snap-1.h5");
  const grancyl::Scene s = gs::scene_from_request(req, tmp.path);
  EXPECT_EQ(s.fill.initial, grancyl::InitialState::kFromFile);
  EXPECT_EQ(fs::path(s.fill.from_file), tmp.path / "src" / "snapshots" / "snap-1.h5");
  for (const char* bad : {"/etc/passwd", "src/../../x", "src/missing.h5", "nosuchrun/a"}) {
    req.mutable_scene()->mutable_fill()->set_from_file(bad);
    try {
      gs::scene_from_request(req, tmp.path);
      ADD_FAILURE() << bad;
    } catch (const gs::ServiceError& e) {
      EXPECT_EQ(e.code(), gs::ErrorCode::kInvalidArgument);
      EXPECT_EQ(std::string(e.what()).rfind("scene.fill.from_file", 0), 0u) << e.what();
    }
  }
}

TEST(Registry, RunsEventsSamplesPersist) {
  TmpDir tmp;
  const fs::path db = tmp.path / "registry.sqlite3";
  {
    gs::RunRegistry reg(db);
    gs::RunRecord r;
    r.run_id = "a";
    r.name = "scene";
    r.scene_toml = "name = \"scene\"\n";
    r.created_ms = 5;
    EXPECT_TRUE(reg.insert_run(r));
    EXPECT_FALSE(reg.insert_run(r));
    r.state = gs::RunState::kRunning;
    r.revolutions_done = 0.25;
    r.queue_order = 3;
    reg.update_run(r);
    gs::RunRecord b = r;
    b.run_id = "b";
    EXPECT_TRUE(reg.insert_run(b));
    for (int i = 0; i < 5; ++i) {
      gs::EventRecord e;
      e.message = "m" + std::to_string(i);
      EXPECT_EQ(reg.append_event("a", e).seq, i + 1);
    }
    EXPECT_EQ(reg.append_event("b", {}).seq, 1);  // per-run numbering
    grancyl::Sample s;
    s.step = 100;
    s.s_a = 0.125;
    s.axial_profile = {0.1, 0.2, -1};
    reg.put_sample("a", s);
    s.s_r = 0.5;
    reg.put_sample("a", s);  // replaces
    s.step = 200;
    reg.put_sample("a", s);
  }
  gs::RunRegistry reg(db);
  const auto r = reg.get_run("a");
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(r->state, gs::RunState::kRunning);
  EXPECT_EQ(r->revolutions_done, 0.25);
  EXPECT_EQ(reg.max_queue_order(), 3);
  EXPECT_EQ(reg.list_runs().size(), 2u);
  EXPECT_FALSE(reg.get_run("zzz").has_value());
  EXPECT_EQ(reg.last_event_seq("a"), 5);
  const auto evs = reg.events("a", 2, 2);
  ASSERT_EQ(evs.size(), 2u);
  EXPECT_EQ(evs[0].seq, 3);
  EXPECT_EQ(evs[1].message, "m3");
  EXPECT_EQ(reg.sample_count("a"), 2);
  gs::SampleQuery q;
  const auto all = reg.samples("a", q);
  ASSERT_EQ(all.size(), 2u);
  EXPECT_EQ(all[0].s_r, 0.5);
  EXPECT_EQ(all[0].axial_profile, (std::vector<double>{0.1, 0.2, -1}));
  q.latest_only = true;
  EXPECT_EQ(reg.samples("a", q).at(0).step, 200);
  q = {};
  q.since_step = 100;
  EXPECT_EQ(reg.samples("a", q).size(), 1u);
}

namespace {

gs::CommandLine parse(std::vector<std::string> args) {
  args.insert(args.begin(), "grancyld");
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  return gs::parse_command_line(static_cast<int>(argv.size()), argv.data());
}

}  // namespace

// GetSamples and GetEvents cut their responses with fill_page: every item once, in order,
// each page within the budget (but never empty), and `truncated` only when items were left.
TEST(Paging, PagesStayWithinTheBudgetAndLoseNothing) {
  std::vector<gs::EventRecord> log(300);
  for (std::size_t i = 0; i < log.size(); ++i) {
    log[i].seq = static_cast<std::int64_t>(i + 1);
    log[i].message = std::string(i % 50, 'x');  // events of different sizes
  }
  const auto convert = [](const gs::EventRecord& e, v1::Event* m) { gs::to_proto(e, m); };
  for (const std::int64_t budget : {1, 500, 4000, 1'000'000}) {
    std::size_t next = 0;
    int pages = 0;
    for (bool more = true; more; ++pages) {
      v1::GetEventsResponse page;
      const std::vector<gs::EventRecord> rest(log.begin() + static_cast<std::ptrdiff_t>(next),
                                              log.end());
      more = gs::fill_page(*page.mutable_events(), rest, convert, 0, budget);
      ASSERT_GT(page.events_size(), 0);
      if (page.events_size() > 1) {
        EXPECT_LE(static_cast<std::int64_t>(page.ByteSizeLong()), budget);
      }
      for (const auto& e : page.events()) EXPECT_EQ(e.seq(), static_cast<std::int64_t>(++next));
    }
    EXPECT_EQ(next, log.size()) << "budget " << budget;
    EXPECT_EQ(pages, budget == 1 ? 300 : pages);        // one event a page at the least
    EXPECT_EQ(pages, budget == 1'000'000 ? 1 : pages);  // all in one when they fit
  }
}

TEST(Paging, RegistryReadsAreBoundedAndSayWhenMoreFollow) {
  EXPECT_EQ(gs::bounded_read(0), gs::kPageRead);  // no limit asked: one page's worth
  EXPECT_EQ(gs::bounded_read(20), 20);
  EXPECT_EQ(gs::bounded_read(gs::kPageRead * 3), gs::kPageRead);
  EXPECT_TRUE(gs::more_than_read(gs::kPageRead, 0));
  EXPECT_TRUE(gs::more_than_read(gs::kPageRead, gs::kPageRead + 1));
  EXPECT_FALSE(gs::more_than_read(gs::kPageRead, gs::kPageRead));  // exactly what was asked
  EXPECT_FALSE(gs::more_than_read(5, 0));
}

TEST(Config, DefaultsFileAndFlags) {
  const gs::CommandLine plain = parse({});
  ASSERT_TRUE(plain.config.has_value());
  EXPECT_EQ(plain.config->listen, "127.0.0.1:50051");  // loopback unless told otherwise
  EXPECT_GE(plain.config->threads_per_run, 1);         // 0 resolved to cores / runs

  TmpDir tmp;
  const fs::path file = tmp.path / "grancyld.toml";
  write(file,
        "listen = \"127.0.0.1:6000\"\ndata_dir = \"/srv/g\"\nmax_concurrent_runs = 3\n"
        "threads_per_run = 2\nmax_particles = 100000\n");
  const gs::CommandLine c = parse({"--config", file.string(), "--max-concurrent-runs", "5"});
  ASSERT_TRUE(c.config.has_value());
  EXPECT_EQ(c.config->listen, "127.0.0.1:6000");
  EXPECT_EQ(c.config->data_dir, fs::path("/srv/g"));
  EXPECT_EQ(c.config->max_concurrent_runs, 5);  // the flag wins over the file
  EXPECT_EQ(c.config->threads_per_run, 2);
  EXPECT_EQ(c.config->max_particles, 100000);

  write(file, "max_concurent_runs = 3\n");
  EXPECT_FALSE(parse({"--config", file.string()}).config.has_value());  // typo: unknown key
  write(file, "max_concurrent_runs = \"3\"\n");
  EXPECT_FALSE(parse({"--config", file.string()}).config.has_value());  // wrong type
  EXPECT_FALSE(parse({"--max-concurrent-runs", "0"}).config.has_value());
  EXPECT_FALSE(parse({"--log-level", "loud"}).config.has_value());
  EXPECT_FALSE(parse({"--no-such-flag"}).config.has_value());
  EXPECT_EQ(plain.config->keepalive, 60);
  write(file, "keepalive = 0\n");  // no pings
  EXPECT_EQ(parse({"--config", file.string()}).config->keepalive, 0);
  EXPECT_FALSE(parse({"--keepalive", "1"}).config.has_value());  // would flood clients
  const gs::CommandLine help = parse({"--help"});
  EXPECT_FALSE(help.config.has_value());
  EXPECT_EQ(help.exit_code, 0);
}

// A bad setting is named as it was given, with its value: the flag, or the file and key.
TEST(Config, ErrorsNameTheSettingAsGivenAndItsValue) {
  gs::CommandLine c = parse({"--max-concurrent-runs", "0"});
  EXPECT_FALSE(c.config.has_value());
  EXPECT_EQ(c.exit_code, 2);
  EXPECT_EQ(c.error, "--max-concurrent-runs 0: allowed range [1, 1024]");
  EXPECT_EQ(parse({"--keepalive", "1"}).error,
            "--keepalive 1: allowed range [10, 86400] s, or 0 for no pings");
  EXPECT_EQ(parse({"--max-snapshot-fps", "0.5e4"}).error,
            "--max-snapshot-fps 5000: allowed range (0, 1000]");
  EXPECT_EQ(parse({"--tls-cert", "c.pem"}).error,
            "--tls-cert c.pem: needs --tls-key too: give both (TLS) or neither (plaintext)");
  TmpDir tmp;
  const fs::path file = tmp.path / "grancyld.toml";
  write(file, "max_concurrent_runs = 0\n");
  EXPECT_EQ(parse({"--config", file.string()}).error,
            file.string() + ": max_concurrent_runs = 0: allowed range [1, 1024]");
  // A flag that overrides the file is named as the flag.
  EXPECT_EQ(parse({"--config", file.string(), "--max-concurrent-runs", "2000"}).error,
            "--max-concurrent-runs 2000: allowed range [1, 1024]");
  write(file, "log_level = \"loud\"\n");
  EXPECT_EQ(parse({"--config", file.string()}).error,
            file.string() +
                ": log_level = \"loud\": must be one of trace, debug, info, warn, error, "
                "critical, off");
  EXPECT_TRUE(parse({"--config", file.string(), "--log-level", "info"}).config.has_value());
  write(file, "tls_key = \"k.pem\"\n");
  EXPECT_EQ(parse({"--config", file.string()}).error,
            file.string() +
                ": tls_key = \"k.pem\": needs tls_cert too: give both (TLS) or neither "
                "(plaintext)");
}

// 0 is no limit for --max-queued-runs too, as for the other limits: the daemon accepts it.
TEST(Config, ZeroMaxQueuedRunsIsAccepted) {
  const gs::CommandLine c = parse({"--max-queued-runs", "0"});
  ASSERT_TRUE(c.config.has_value()) << c.error;
  EXPECT_EQ(c.config->max_queued_runs, 0);
  TmpDir tmp;
  const fs::path file = tmp.path / "grancyld.toml";
  write(file, "max_queued_runs = -1\n");
  EXPECT_EQ(parse({"--config", file.string()}).error,
            file.string() + ": max_queued_runs = -1: must be >= 0 (0: no limit)");
}

namespace {

// A registry as a daemon leaves it after `fruitless` restarts that each found the run running
// at step 400 and replayed it from its checkpoint at 100 (RESUMED, CHECKPOINT and so on at
// other steps in between), then one more crash; `last_recovered_at` moves the newest restart.
void prepare_crashing_run(const fs::path& db, int fruitless, std::int64_t last_recovered_at) {
  gs::RunRegistry reg(db);
  gs::RunRecord r;
  r.run_id = "crashy";
  r.name = "tiny";
  r.scene_toml =
      "name = \"tiny\"\nrevolutions = 0.02\nthreads = 1\n[drum]\ndiameter = 10.0\n"
      "length = 8.0\nomega = 0.5\n[fill]\nn = 100\n";
  r.revolutions_planned = 0.02;
  r.omega = 0.5;
  r.threads = 1;
  ASSERT_TRUE(reg.insert_run(r));
  const auto event = [&](gs::EventType type, std::int64_t step, const std::string& message) {
    gs::EventRecord e;
    e.type = type;
    e.step = step;
    e.message = message;
    reg.append_event("crashy", e);
  };
  event(gs::EventType::kStarted, 0, "");
  for (int k = 0; k < fruitless; ++k) {
    const std::int64_t at = k + 1 == fruitless ? last_recovered_at : 400;
    event(gs::EventType::kRecovered, at,
          "daemon restarted while the run was running; continuing from the newest checkpoint");
    event(gs::EventType::kQueued, at, "waiting for a worker");
    event(gs::EventType::kResumed, 100, "resumed from checkpoints/ckpt-000000000100.h5");
    for (int c = 0; c < 3; ++c) event(gs::EventType::kCheckpoint, 200 + c, "checkpoints/x.h5");
  }
  r.state = gs::RunState::kRunning;
  r.step = 400;
  reg.update_run(r);
}

gs::RunState state_after_recovery(const fs::path& dir, std::string* error = nullptr) {
  gs::RunRegistry reg(dir / "registry.sqlite3");
  gs::ManagerOptions o;
  o.data_dir = dir;
  gs::RunManager m(reg, o);
  m.recover();
  const gs::RunView v = m.get("crashy");
  if (error) *error = v.record.last_error;
  m.shutdown();
  return v.record.state;
}

}  // namespace

TEST(Recovery, ARunThatKeepsTakingTheDaemonDownIsPaused) {
  // Five restarts found it at the same step, each after a replay from its checkpoint: the
  // sixth does not start it again (it would crash the daemon again).
  TmpDir tmp;
  prepare_crashing_run(tmp.path / "registry.sqlite3", 5, 400);
  std::string error;
  EXPECT_EQ(state_after_recovery(tmp.path, &error), gs::RunState::kPaused);
  EXPECT_NE(error.find("without the run making progress"), std::string::npos) << error;
}

TEST(Recovery, ARunThatGotFurtherBetweenRestartsIsResumed) {
  // The newest restart found it at an earlier step (300): that one was not the same crash.
  TmpDir tmp;
  // Requeued (or already taken by a worker), not paused, failed or cancelled.
  const auto requeued = [](gs::RunState s) {
    return s == gs::RunState::kQueued || s == gs::RunState::kRunning;
  };
  prepare_crashing_run(tmp.path / "registry.sqlite3", 5, 300);
  EXPECT_TRUE(requeued(state_after_recovery(tmp.path)));
  TmpDir few;  // four fruitless restarts are not yet enough
  prepare_crashing_run(few.path / "registry.sqlite3", 4, 400);
  EXPECT_TRUE(requeued(state_after_recovery(few.path)));
}

TEST(Recovery, SamplesOfTheAttemptThatDiedAreForgotten) {
  // The registry holds samples up to step 1000 of an attempt that died without a checkpoint;
  // the run starts again from step 0 and ends at step 63 (0.02 revolutions): none of the dead
  // attempt's later samples may be reported as this run's.
  TmpDir tmp;
  prepare_crashing_run(tmp.path / "registry.sqlite3", 0, 0);
  {
    gs::RunRegistry reg(tmp.path / "registry.sqlite3");
    for (std::int64_t step = 100; step <= 1000; step += 100) {
      grancyl::Sample s;
      s.step = step;
      reg.put_sample("crashy", s);
    }
  }
  gs::RunRegistry reg(tmp.path / "registry.sqlite3");
  gs::ManagerOptions o;
  o.data_dir = tmp.path;
  gs::RunManager m(reg, o);
  m.recover();
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (!gs::is_terminal(m.get("crashy").record.state) && std::chrono::steady_clock::now() < until)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  const gs::RunView v = m.get("crashy");
  ASSERT_EQ(v.record.state, gs::RunState::kFinished) << v.record.last_error;
  const auto samples = reg.samples("crashy", {});
  ASSERT_FALSE(samples.empty());
  for (const auto& s : samples) EXPECT_LE(s.step, v.record.step);
  m.shutdown();
}

// ---- frames in parts (StreamSnapshots max_message_bytes)

namespace {

v1::Frame frame_of(int n, v1::PositionEncoding enc, bool velocities) {
  v1::Frame f;
  f.set_step(4242);
  f.set_time(21.21);
  f.set_revolutions(1.5);
  f.set_total_particles(static_cast<std::uint32_t>(2 * n));
  f.set_encoding(enc);
  f.set_drum_diameter(30);
  f.set_drum_length(120);
  f.set_frames_dropped(3);
  f.mutable_quant_origin()->set_x(-15);
  f.mutable_quant_scale()->set_x(0.001);
  for (int i = 0; i < n; ++i) {
    f.add_id(static_cast<std::uint32_t>(7 * i + (i % 3) * 100000));  // varints of 1 to 3 bytes
    f.mutable_species()->push_back(static_cast<char>(i % 2));
    f.add_diameter(i % 2 ? 1.8f : 1.0f);
    if (enc == v1::POSITION_ENCODING_UINT16) {
      for (int b = 0; b < 6; ++b) f.mutable_xyz_u16()->push_back(static_cast<char>((i + b) & 0xff));
    } else {
      f.add_x(0.1f * static_cast<float>(i));
      f.add_y(-0.2f * static_cast<float>(i));
      f.add_z(0.3f * static_cast<float>(i));
    }
    if (velocities) {
      f.add_vx(static_cast<float>(i));
      f.add_vy(static_cast<float>(-i));
      f.add_vz(0.5f);
    }
  }
  return f;
}

// The parts' per-particle fields appended in order, and their header from part 0.
v1::Frame joined(const std::vector<v1::Frame>& parts) {
  v1::Frame w = parts.at(0);
  for (std::size_t k = 1; k < parts.size(); ++k) {
    const v1::Frame& p = parts[k];
    w.mutable_id()->MergeFrom(p.id());
    w.mutable_species()->append(p.species());
    w.mutable_xyz_u16()->append(p.xyz_u16());
    w.mutable_diameter()->MergeFrom(p.diameter());
    w.mutable_x()->MergeFrom(p.x());
    w.mutable_y()->MergeFrom(p.y());
    w.mutable_z()->MergeFrom(p.z());
    w.mutable_vx()->MergeFrom(p.vx());
    w.mutable_vy()->MergeFrom(p.vy());
    w.mutable_vz()->MergeFrom(p.vz());
  }
  w.clear_part();
  w.clear_parts();
  return w;
}

}  // namespace

TEST(FrameParts, AFrameThatFitsGoesWhole) {
  const v1::Frame f = frame_of(100, v1::POSITION_ENCODING_FLOAT32, true);
  const auto parts = gs::split_frame(f, 1 << 20);
  ASSERT_EQ(parts.size(), 1u);
  EXPECT_EQ(parts[0].part(), 0u);
  EXPECT_EQ(parts[0].parts(), 1u);
  v1::Frame back = parts[0];
  back.clear_part();
  back.clear_parts();
  EXPECT_EQ(back.SerializeAsString(), f.SerializeAsString());
}

TEST(FrameParts, ALargeFrameIsCutIntoPartsThatFitAndJoinBackExactly) {
  for (const auto enc : {v1::POSITION_ENCODING_FLOAT32, v1::POSITION_ENCODING_UINT16})
    for (const bool velocities : {false, true}) {
      const v1::Frame f = frame_of(5000, enc, velocities);
      const std::size_t limit = 16 << 10;
      ASSERT_GT(f.ByteSizeLong(), 4 * limit);
      const auto parts = gs::split_frame(f, limit);
      ASSERT_GE(parts.size(), 5u);
      // No more parts than the size needs with headers: within one of the ideal count.
      EXPECT_LE(parts.size(), f.ByteSizeLong() / limit + 2);
      int particles = 0;
      for (std::size_t k = 0; k < parts.size(); ++k) {
        const v1::Frame& p = parts[k];
        EXPECT_LE(p.ByteSizeLong(), limit) << "part " << k;
        EXPECT_EQ(p.part(), k);
        EXPECT_EQ(p.parts(), parts.size());
        EXPECT_EQ(p.step(), f.step());
        EXPECT_EQ(p.total_particles(), f.total_particles());
        EXPECT_EQ(p.frames_dropped(), f.frames_dropped());
        EXPECT_EQ(p.drum_length(), f.drum_length());
        EXPECT_EQ(p.quant_scale().x(), f.quant_scale().x());
        EXPECT_GT(p.id_size(), 0);
        EXPECT_EQ(p.species().size(), static_cast<std::size_t>(p.id_size()));
        particles += p.id_size();
      }
      EXPECT_EQ(particles, f.id_size());
      EXPECT_EQ(joined(parts).SerializeAsString(), f.SerializeAsString())
          << "encoding " << enc << ", velocities " << velocities;
    }
}

TEST(FrameParts, ALimitBelowOneParticleIsRefused) {
  const v1::Frame f = frame_of(10, v1::POSITION_ENCODING_FLOAT32, true);
  EXPECT_THROW(gs::split_frame(f, 40), std::length_error);
}

TEST(FrameParts, AFrameAtTheLimitGoesWholeAndOneByteLessSplitsIt) {
  v1::Frame f = frame_of(3000, v1::POSITION_ENCODING_FLOAT32, false);
  v1::Frame sent = f;
  sent.set_parts(1);  // a whole frame goes out with parts = 1: that is what must fit
  const std::size_t size = sent.ByteSizeLong();
  const auto at = gs::split_frame(f, size);
  ASSERT_EQ(at.size(), 1u);
  EXPECT_LE(at[0].ByteSizeLong(), size);
  const auto below = gs::split_frame(f, size - 1);
  EXPECT_EQ(below.size(), 2u);
  for (const auto& p : below) EXPECT_LE(p.ByteSizeLong(), size - 1);
}

// Every repeated or bytes field of Frame is one entry (or a fixed number of bytes) per
// particle, and split_frame must slice it: a field added to the message without being added
// to the splitter would be sent whole in every part. Each one is filled here, so joined()
// reproduces the frame only if the splitter slices each (the join test above).
TEST(FrameParts, EveryPerParticleFieldOfFrameIsSliced) {
  const std::set<std::string> sliced = {"id", "species", "diameter", "x",  "y",
                                        "z",  "xyz_u16", "vx",       "vy", "vz"};
  const auto* d = v1::Frame::descriptor();
  for (int i = 0; i < d->field_count(); ++i) {
    const auto* field = d->field(i);
    const bool per_particle =
        field->is_repeated() || field->type() == google::protobuf::FieldDescriptor::TYPE_BYTES;
    EXPECT_EQ(per_particle, sliced.count(field->name()) == 1) << field->name();
  }
  // And each of them is filled by frame_of in one encoding or the other.
  const v1::Frame a = frame_of(4, v1::POSITION_ENCODING_FLOAT32, true);
  const v1::Frame b = frame_of(4, v1::POSITION_ENCODING_UINT16, true);
  for (const auto& name : sliced) {
    const auto* field = d->FindFieldByName(name);
    const auto* r = v1::Frame::GetReflection();
    const bool filled = field->is_repeated() ? r->FieldSize(a, field) + r->FieldSize(b, field) > 0
                                             : r->HasField(a, field) || r->HasField(b, field);
    EXPECT_TRUE(filled) << name;
  }
}
