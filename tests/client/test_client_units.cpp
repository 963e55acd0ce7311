// grancyl-client's pure parts: exit codes and messages, formatting, progress lines, resumable
// fetch decisions, snapshot requests, scene geometry, frame decoding and the plot files.
#include <gtest/gtest.h>
#include <png.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "connection.hpp"
#include "exit_codes.hpp"
#include "fetch_plan.hpp"
#include "frame_decode.hpp"
#include "grancyl/scene.hpp"
#include "json_text.hpp"
#include "plot_data.hpp"
#include "progress.hpp"
#include "run_format.hpp"
#include "scene_geometry.hpp"
#include "snapshot_request.hpp"
#include "status_mapping.hpp"

namespace gc = grancyl::client;
namespace v1 = grancyl::v1;
namespace fs = std::filesystem;

TEST(ClientStatus, ExitCodes) {
  EXPECT_EQ(gc::exit_code_for(grpc::StatusCode::UNAVAILABLE, true), gc::ExitCode::kUnreachable);
  EXPECT_EQ(gc::exit_code_for(grpc::StatusCode::UNAVAILABLE, false), gc::ExitCode::kUnreachable);
  EXPECT_EQ(gc::exit_code_for(grpc::StatusCode::DEADLINE_EXCEEDED, false),
            gc::ExitCode::kUnreachable);
  EXPECT_EQ(gc::exit_code_for(grpc::StatusCode::DEADLINE_EXCEEDED, true), gc::ExitCode::kServer);
  EXPECT_EQ(gc::exit_code_for(grpc::StatusCode::NOT_FOUND, true), gc::ExitCode::kServer);
  EXPECT_EQ(gc::exit_code_for(grpc::StatusCode::INVALID_ARGUMENT, false), gc::ExitCode::kServer);
}

TEST(ClientStatus, MessagesSayWhatToDo) {
  EXPECT_EQ(gc::unreachable_message("127.0.0.1:50051"),
            "cannot reach grancyld at 127.0.0.1:50051: is it running? start it with "
            "`grancyld --data-dir DIR`");
  const std::string m = gc::server_error_message(
      "pause run r1", grpc::Status(grpc::StatusCode::NOT_FOUND, "no run 'r1'"));
  EXPECT_EQ(m, "pause run r1: NOT_FOUND: no run 'r1' (list runs with `grancyl-client list`)");
  // Hints that fit the message: none for a health service or an artifact; a size limit is not
  // a busy server.
  const auto message = [](grpc::StatusCode code, const char* text) {
    return gc::server_error_message("x", grpc::Status(code, text));
  };
  EXPECT_EQ(message(grpc::StatusCode::NOT_FOUND, "service name unknown"),
            "x: NOT_FOUND: service name unknown");
  EXPECT_EQ(message(grpc::StatusCode::NOT_FOUND, "no artifact 'a.h5'"),
            "x: NOT_FOUND: no artifact 'a.h5'");
  EXPECT_EQ(message(grpc::StatusCode::RESOURCE_EXHAUSTED,
                    "scene has 300 particles; this server allows at most 100 (--max-particles)"),
            "x: RESOURCE_EXHAUSTED: scene has 300 particles; this server allows at most 100 "
            "(--max-particles) (a limit set by the server's operator: retrying will not help)");
  EXPECT_EQ(message(grpc::StatusCode::RESOURCE_EXHAUSTED,
                    "run queue is full (8 runs waiting; see --max-queued-runs)"),
            "x: RESOURCE_EXHAUSTED: run queue is full (8 runs waiting; see --max-queued-runs) "
            "(the server is busy; try again later)");
  const char* active =
      "3 runs are not finished yet; this server holds at most 3 unfinished runs "
      "(--max-active-runs): cancel some or wait for them";
  EXPECT_EQ(message(grpc::StatusCode::RESOURCE_EXHAUSTED, active),
            std::string("x: RESOURCE_EXHAUSTED: ") + active);
  EXPECT_EQ(message(grpc::StatusCode::RESOURCE_EXHAUSTED, "too many open streams: 9 of at most 8"),
            "x: RESOURCE_EXHAUSTED: too many open streams: 9 of at most 8 (the server is busy; "
            "try again later)");
  const auto e = gc::error_for(grpc::Status(grpc::StatusCode::UNAVAILABLE, "connect failed"),
                               "list runs", "h:1", false);
  EXPECT_EQ(e.code(), gc::ExitCode::kUnreachable);
  EXPECT_NE(std::string(e.what()).find("cannot reach grancyld at h:1"), std::string::npos);
  const auto down = gc::error_for(grpc::Status(grpc::StatusCode::UNAVAILABLE, "shutting down"),
                                  "list runs", "h:1", true);
  EXPECT_NE(std::string(down.what()).find("shutting down"), std::string::npos);
  EXPECT_EQ(std::string(down.what()).find('\n'), std::string::npos);
}

// The reasons gRPC 1.51 gives for a channel that never connected (its UNAVAILABLE messages),
// each said in words with the option to check; a refused connection keeps the plain hint.
TEST(ClientStatus, UnreachableSaysWhy) {
  const auto why = [](const char* details, gc::Transport t = {}) {
    return gc::unreachable_message("h:5", details, t);
  };
  const gc::Transport tls{true, false}, mtls{true, true};
  EXPECT_EQ(why("failed to connect to all addresses; last error: UNKNOWN: ipv4:127.0.0.1:5: "
                "Failed to connect to remote host: Connection refused"),
            "cannot reach grancyld at h:5: is it running? start it with `grancyld --data-dir DIR`");
  EXPECT_EQ(why("DNS resolution failed for h:5: C-ares status is not ARES_SUCCESS qtype=A name=h "
                "is_balancer=0: Domain name not found"),
            "cannot reach grancyld at h:5: the host name does not resolve; check --server");
  EXPECT_EQ(why("DNS resolution failed for [::1: unparseable host:port"),
            "cannot reach grancyld at h:5: not a HOST:PORT address; check --server (e.g. "
            "127.0.0.1:50051)");
  const char* plaintext_server =
      "failed to connect to all addresses; last error: UNKNOWN: ipv4:127.0.0.1:5: Ssl handshake "
      "failed: SSL_ERROR_SSL: error:0A00010B:SSL routines::wrong version number";
  EXPECT_EQ(why(plaintext_server, tls),
            "cannot reach grancyld at h:5 over TLS: the server may not use TLS (leave out "
            "--tls-ca for a plaintext grancyld)");
  const char* closed =
      "failed to connect to all addresses; last error: UNAVAILABLE: ipv4:127.0.0.1:5: Socket "
      "closed";
  EXPECT_EQ(why(closed),
            "cannot reach grancyld at h:5: the server closed the connection; it may "
            "require TLS: check --tls-ca");
  EXPECT_NE(why(closed, tls)
                .find("it may require a client certificate: check --tls-cert and "
                      "--tls-key"),
            std::string::npos);
  EXPECT_NE(why("... Ssl handshake failed: SSL_ERROR_SSL: error:0A000086:SSL "
                "routines::certificate verify failed",
                tls)
                .find("not signed by the CA in --tls-ca"),
            std::string::npos);
  EXPECT_NE(why("... Peer name elsewhere.example is not in peer certificate", tls)
                .find("check --tls-server-name"),
            std::string::npos);
  EXPECT_NE(why("... Ssl handshake failed: SSL_ERROR_SSL: something else", mtls)
                .find("the TLS handshake failed; check --tls-ca, --tls-cert and --tls-key"),
            std::string::npos);
  // Through error_for, as a failed call reports it.
  const auto e = gc::error_for(grpc::Status(grpc::StatusCode::UNAVAILABLE, plaintext_server),
                               "list runs", "h:5", false, tls);
  EXPECT_EQ(e.code(), gc::ExitCode::kUnreachable);
  EXPECT_NE(std::string(e.what()).find("the server may not use TLS"), std::string::npos);
}

TEST(ClientConnection, ServerAddresses) {
  for (const char* ok :
       {"127.0.0.1:50051", "localhost:1", "grancyl.example.org:65535", "[::1]:50051",
        "[fe80::1%eth0]:7", "unix:/run/grancyl.sock", "dns:///h:50051", "ipv4:127.0.0.1:5"})
    EXPECT_FALSE(gc::server_address_problem(ok)) << ok;
  const auto problem = [](const char* a) { return gc::server_address_problem(a).value_or(""); };
  EXPECT_EQ(problem("garbage"),
            "no port: give HOST:PORT, e.g. 127.0.0.1:50051 ([::1]:50051 for "
            "IPv6)");
  EXPECT_NE(problem("[::1").find("not an address"), std::string::npos);
  EXPECT_NE(problem("::1:50051").find("IPv6 address goes in brackets"), std::string::npos);
  EXPECT_NE(problem(":50051").find("not a host name"), std::string::npos);
  EXPECT_NE(problem("ho st:5").find("not a host name"), std::string::npos);
  for (const char* port : {"h:", "h:0", "h:99999", "h:http", "h:-1"})
    EXPECT_NE(problem(port).find("the port must be a number in [1, 65535]"), std::string::npos)
        << port;
}

TEST(ClientFormat, StatesAndDurations) {
  EXPECT_EQ(gc::state_name(v1::RUN_STATE_RUNNING), "running");
  EXPECT_EQ(gc::event_kind_name(v1::EVENT_KIND_CHECKPOINT), "checkpoint");
  EXPECT_EQ(gc::parse_state("paused"), v1::RUN_STATE_PAUSED);
  EXPECT_EQ(gc::parse_state("RUN_STATE_FINISHED"), v1::RUN_STATE_FINISHED);
  EXPECT_FALSE(gc::parse_state("sleeping"));
  EXPECT_FALSE(gc::parse_state("unspecified"));
  EXPECT_TRUE(gc::is_terminal(v1::RUN_STATE_FAILED));
  EXPECT_FALSE(gc::is_terminal(v1::RUN_STATE_PAUSED));
  EXPECT_EQ(gc::format_duration(42), "42s");
  EXPECT_EQ(gc::format_duration(185), "3m05s");
  EXPECT_EQ(gc::format_duration(3720), "1h02m");
  EXPECT_EQ(gc::format_duration(90000), "1d01h");
  EXPECT_EQ(gc::format_duration(-1), "-");
  // A drum steered almost to rest: no integer overflow into a negative ETA.
  EXPECT_EQ(gc::format_duration(1e300), ">100y");
  EXPECT_EQ(gc::format_duration(9.3e18), ">100y");
  v1::RunInfo slow;
  slow.set_omega(1.58e-16);
  const auto details = gc::run_details(slow);
  EXPECT_NE(std::find(details.begin(), details.end(),
                      std::string("omega:              1.58e-16 rad/MD time")),
            details.end());
  EXPECT_EQ(gc::format_si(3210000), "3.21M");
  EXPECT_EQ(gc::format_si(512), "512");
  EXPECT_EQ(gc::format_si(12345), "12.3k");
}

TEST(ClientFormat, SegregationSoFar) {
  EXPECT_TRUE(gc::segregation_details({}).empty());
  // S_r rises to +0.41, then an inverted -0.52 outweighs it; the newest sample has 3 bands.
  std::vector<v1::Sample> s(4);
  const double revs[] = {0, 10, 15, 20}, s_r[] = {-0.13, 0.41, -0.52, 0.05};
  for (int k = 0; k < 4; ++k) {
    s[k].set_revolutions(revs[k]);
    s[k].set_s_r(s_r[k]);
    s[k].set_s_a(0.01 * k);
  }
  s[3].set_bands(3);
  const auto l = gc::segregation_details(s);
  ASSERT_EQ(l.size(), 2u);
  EXPECT_EQ(l[0], "S_a, S_r:           0.0300, +0.0500 at revolution 20.00 (3 bands)");
  EXPECT_EQ(l[1], "S_r peak:           -0.5200 at revolution 15.00");
  s.resize(1);
  s[0].set_bands(1);
  EXPECT_EQ(gc::segregation_details(s)[0],
            "S_a, S_r:           0.0000, -0.1300 at revolution 0.00 (1 band)");
}

TEST(ClientFormat, TableAndSummary) {
  v1::RunInfo r;
  r.set_run_id("quick-1");
  r.set_name("quick");
  r.set_state(v1::RUN_STATE_RUNNING);
  r.set_revolutions_done(5);
  r.set_revolutions_planned(20);
  r.set_eta_seconds(75);
  r.set_step(1234);
  const auto table = gc::run_table({r});
  ASSERT_EQ(table.size(), 2u);
  EXPECT_EQ(table[0].rfind("RUN ID", 0), 0u);
  EXPECT_NE(table[1].find("quick-1"), std::string::npos);
  EXPECT_NE(table[1].find("running"), std::string::npos);
  EXPECT_NE(table[1].find("5.0/20.0"), std::string::npos);
  EXPECT_NE(table[1].find("25.0%"), std::string::npos);
  EXPECT_NE(table[1].find("1m15s"), std::string::npos);
  EXPECT_EQ(gc::run_summary(r), "quick-1: running at revolution 5.00 of 20.00 (step 1234)");
  const std::string json = gc::to_json(r);
  EXPECT_NE(json.find("\"run_id\":\"quick-1\""), std::string::npos);
  EXPECT_NE(json.find("\"state\":\"RUN_STATE_RUNNING\""), std::string::npos);
  EXPECT_EQ(json.find('\n'), std::string::npos);
  v1::Event e;
  e.set_seq(3);
  e.set_kind(v1::EVENT_KIND_CHECKPOINT);
  e.set_revolutions(10);
  e.set_step(2000);
  e.set_message("checkpoints/c.h5");
  const std::string line = gc::event_line(e);
  EXPECT_NE(line.find("checkpoint"), std::string::npos);
  EXPECT_NE(line.find("rev 10.00"), std::string::npos);
  EXPECT_NE(line.find("checkpoints/c.h5"), std::string::npos);
}

TEST(ClientProgress, LinesAndBar) {
  const gc::SampleView v{135, 270, 0.41234, 0.05123, 3.21e6, 3725};
  EXPECT_EQ(gc::sample_line(v),
            "rev 135.00/270.00  S_a 0.4123  S_r 0.0512  3.21M p-steps/s  ETA 1h02m");
  const std::string bar = gc::progress_bar_line(v, 120);
  EXPECT_EQ(bar.front(), '[');
  EXPECT_NE(bar.find(" 50.0%"), std::string::npos);
  EXPECT_LE(bar.size(), 120u);
  const auto close = bar.find(']');
  const std::string cells = bar.substr(1, close - 1);
  EXPECT_EQ(std::count(cells.begin(), cells.end(), '#'), static_cast<long>(cells.size() / 2));
  EXPECT_LE(gc::progress_bar_line(v, 60).size(), 60u);  // narrow terminal: cut, not wrapped
  // An 80- or 60-column terminal loses the bar (then the throughput), never the ETA.
  for (int columns : {80, 60}) {
    const std::string narrow = gc::progress_bar_line(v, columns);
    EXPECT_LE(narrow.size(), static_cast<std::size_t>(columns));
    EXPECT_NE(narrow.find("ETA 1h02m"), std::string::npos) << narrow;
    EXPECT_NE(narrow.find(" 50.0%"), std::string::npos) << narrow;
  }
}

TEST(ClientProgress, EtaFromObservedRate) {
  gc::EtaEstimator eta(100);
  EXPECT_EQ(eta.eta_seconds(), -1);
  eta.set_server_estimate(500);
  eta.add(0, 10);
  EXPECT_EQ(eta.eta_seconds(), 500);  // one point gives no rate yet
  eta.add(10, 20);                    // 1 revolution per second
  EXPECT_DOUBLE_EQ(eta.eta_seconds(), 80);
  eta.add(20, 100);
  EXPECT_DOUBLE_EQ(eta.eta_seconds(), 0);
}

TEST(ClientFetch, Plan) {
  using gc::FetchAction;
  auto p = gc::plan_fetch(-1, "", 100, "e1");
  EXPECT_EQ(p.action, FetchAction::kRestart);
  EXPECT_EQ(p.offset, 0);
  p = gc::plan_fetch(100, "e1", 100, "e1");
  EXPECT_EQ(p.action, FetchAction::kSkip);
  p = gc::plan_fetch(100, "", 100, "e1");  // same size, not fetched here: not trusted
  EXPECT_EQ(p.action, FetchAction::kRestart);
  p = gc::plan_fetch(100, "old", 100, "e1");  // same size, different contents
  EXPECT_EQ(p.action, FetchAction::kRestart);
  p = gc::plan_fetch(40, "e1", 100, "e1");
  EXPECT_EQ(p.action, FetchAction::kResume);
  EXPECT_EQ(p.offset, 40);
  EXPECT_TRUE(p.check_etag);
  p = gc::plan_fetch(40, "", 100, "e1");  // unknown etag: the prefix may be anyone's
  EXPECT_EQ(p.action, FetchAction::kRestart);
  EXPECT_EQ(p.offset, 0);
  p = gc::plan_fetch(40, "old", 100, "e1");
  EXPECT_EQ(p.action, FetchAction::kRestart);
  p = gc::plan_fetch(140, "e1", 100, "e1");  // longer than the original
  EXPECT_EQ(p.action, FetchAction::kRestart);
}

TEST(ClientFetch, SidecarsComeBeforeTheFilesTheyDescribe) {
  const std::vector<std::string> order = gc::fetch_order(
      {"checkpoints/c.h5", "snapshots.h5", "snapshots.h5.xmf", "timeseries.h5", "scene.toml"});
  EXPECT_EQ(order, (std::vector<std::string>{"snapshots.h5.xmf", "checkpoints/c.h5", "snapshots.h5",
                                             "timeseries.h5", "scene.toml"}));
}

TEST(ClientFetch, SafeLocalPaths) {
  const fs::path d = "/tmp/out";
  EXPECT_EQ(gc::local_path_for(d, "checkpoints/c.h5"), fs::path("/tmp/out/checkpoints/c.h5"));
  EXPECT_FALSE(gc::local_path_for(d, "../x"));
  EXPECT_FALSE(gc::local_path_for(d, "a/../../x"));
  EXPECT_FALSE(gc::local_path_for(d, "/etc/passwd"));
  EXPECT_FALSE(gc::local_path_for(d, "a//b"));
  EXPECT_FALSE(gc::local_path_for(d, ""));
  EXPECT_FALSE(gc::local_path_for(d, "a\\b"));
  EXPECT_FALSE(gc::local_path_for(d, gc::FetchManifest::kFileName));
}

TEST(ClientFetch, ManifestPersists) {
  const fs::path dir = fs::path(::testing::TempDir()) / "grancyl_client_manifest";
  fs::remove_all(dir);
  fs::create_directories(dir);
  {
    gc::FetchManifest m(dir);
    EXPECT_EQ(m.etag("a.h5"), "");
    m.record("a.h5", "e1");
    m.record("dir/b c.h5", "e2");
  }
  gc::FetchManifest again(dir);
  EXPECT_EQ(again.etag("a.h5"), "e1");
  EXPECT_EQ(again.etag("dir/b c.h5"), "e2");
  fs::remove_all(dir);
}

TEST(ClientSnapshot, Requests) {
  EXPECT_EQ(gc::parse_slab("10:20"), std::make_pair(10.0, 20.0));
  EXPECT_EQ(gc::parse_slab("-1.5:2e1"), std::make_pair(-1.5, 20.0));
  for (const char* bad : {"10", "20:10", "a:b", "1:2:3", ":", "1:"})
    EXPECT_THROW(gc::parse_slab(bad), gc::ClientError) << bad;
  gc::SnapshotArgs a;
  a.run_id = "r";
  a.fraction = 0.25;
  a.species = "big";
  a.slab = "5:9";
  const auto req = gc::snapshot_request(a);
  EXPECT_EQ(req.run_id(), "r");
  EXPECT_EQ(req.max_frames(), 1);
  EXPECT_DOUBLE_EQ(req.fraction(), 0.25);
  ASSERT_EQ(req.species_size(), 1);
  EXPECT_EQ(req.species(0), v1::SPECIES_BIG);
  EXPECT_DOUBLE_EQ(req.slab().z_min(), 5);
  EXPECT_DOUBLE_EQ(req.slab().z_max(), 9);
  a.fraction = 1.5;
  EXPECT_THROW(gc::snapshot_request(a), gc::ClientError);
  a.fraction = 0;  // given, and outside (0, 1]: refused, not taken as "all"
  EXPECT_THROW(gc::snapshot_request(a), gc::ClientError);
  a.fraction = std::nan("");
  EXPECT_THROW(gc::snapshot_request(a), gc::ClientError);
  a.fraction.reset();
  EXPECT_EQ(gc::snapshot_request(a).fraction(), 0.0);  // unset on the wire: all
  a.species = "medium";
  try {
    gc::snapshot_request(a);
    FAIL();
  } catch (const gc::ClientError& e) {
    EXPECT_EQ(e.code(), gc::ExitCode::kUsage);
  }
}

TEST(ClientScene, Geometry) {
  const auto g = gc::scene_geometry(
      "name = \"x\"\n[drum]\ndiameter = 20.0\nlength = 24.0\n"
      "[output]\nradial_bin = 0.5\n");
  EXPECT_DOUBLE_EQ(g.drum_diameter, 20);
  EXPECT_DOUBLE_EQ(g.drum_length, 24);
  EXPECT_DOUBLE_EQ(g.radial_bin, 0.5);
  EXPECT_DOUBLE_EQ(g.axial_bin, 2.5);  // default
  EXPECT_THROW(gc::scene_geometry("[drum\n"), std::runtime_error);
}

// The client reads scenes without the engine's parser, so it keeps its own copy of the few
// defaults it needs; this test (which may link the engine, the client may not) keeps them equal.
TEST(ClientScene, DefaultsAreTheEngines) {
  const auto g = gc::scene_geometry("name = \"x\"\n");
  const grancyl::Scene s = grancyl::default_scene();
  EXPECT_EQ(g.drum_diameter, s.drum.diameter);
  EXPECT_EQ(g.drum_length, s.drum.length);
  EXPECT_EQ(g.axial_bin, s.output.axial_bin);
  EXPECT_EQ(g.radial_bin, s.output.radial_bin);
  EXPECT_EQ(g.b, s.fill.b);
  EXPECT_EQ(g.periodic, s.drum.periodic);
}

TEST(ClientFrames, DecodesBothEncodings) {
  v1::Frame w;
  w.set_step(7);
  w.set_revolutions(1.5);
  w.set_drum_diameter(10);
  w.set_drum_length(20);
  for (std::uint32_t i = 0; i < 2; ++i) {
    w.add_id(i);
    w.add_diameter(i ? 1.8f : 1.0f);
  }
  w.set_species(std::string("\x00\x01", 2));
  w.add_x(1), w.add_x(2), w.add_y(3), w.add_y(4), w.add_z(5), w.add_z(6);
  auto d = gc::decode_frame(w);
  EXPECT_EQ(d.frame.step, 7);
  EXPECT_EQ(d.frame.x, (std::vector<float>{1, 2}));
  EXPECT_EQ(d.frame.species, (std::vector<std::uint8_t>{0, 1}));
  EXPECT_DOUBLE_EQ(d.drum_length, 20);

  v1::Frame q = w;
  q.clear_x(), q.clear_y(), q.clear_z();
  q.set_encoding(v1::POSITION_ENCODING_UINT16);
  q.mutable_quant_origin()->set_x(-5);
  q.mutable_quant_scale()->set_x(0.5);
  q.mutable_quant_scale()->set_y(1);
  q.mutable_quant_scale()->set_z(2);
  // particle 0: (2, 3, 4) counts; particle 1: (300, 0, 1) counts, little-endian
  const unsigned char raw[12] = {2, 0, 3, 0, 4, 0, 0x2c, 0x01, 0, 0, 1, 0};
  q.set_xyz_u16(std::string(reinterpret_cast<const char*>(raw), sizeof raw));
  d = gc::decode_frame(q);
  EXPECT_FLOAT_EQ(d.frame.x[0], -5 + 2 * 0.5);
  EXPECT_FLOAT_EQ(d.frame.y[0], 3);
  EXPECT_FLOAT_EQ(d.frame.z[0], 8);
  EXPECT_FLOAT_EQ(d.frame.x[1], -5 + 300 * 0.5);
  EXPECT_FLOAT_EQ(d.frame.z[1], 2);

  v1::Frame bad = w;
  bad.add_x(9);
  EXPECT_THROW(gc::decode_frame(bad), gc::ClientError);
}

TEST(ClientJson, Strings) {
  EXPECT_EQ(gc::json_string("a\"b\\c\n"), "\"a\\\"b\\\\c\\n\"");
  EXPECT_EQ(gc::json_string(std::string("\x01", 1)), "\"\\u0001\"");
  EXPECT_EQ(gc::json_string("tab\there \x7f"), "\"tab\\there \\u007f\"");  // DEL too (TOML's rule)
  EXPECT_EQ(gc::json_string("\xc3\xa9"), "\"\xc3\xa9\"");                  // UTF-8 passes as it is
}

TEST(ClientPlots, AverageAndPadding) {
  grancyl::SurfaceProfile a{{0, 1}, {1, NAN}, {2, 2}}, b{{0, 1}, {3, NAN}, {NAN, 4}};
  const auto m = gc::average_profiles({a, b});
  EXPECT_DOUBLE_EQ(m.small[0], 2);
  EXPECT_TRUE(std::isnan(m.small[1]));
  EXPECT_DOUBLE_EQ(m.big[0], 2);
  EXPECT_DOUBLE_EQ(m.big[1], 3);
  const auto p = gc::padded({{0.5}, {0.1, 0.2, 0.3}});
  EXPECT_EQ(p[0], (std::vector<double>{0.5, -1, -1}));
}

TEST(PlotData, TheRadialPlotStopsAtTheBedsDepth) {
  // 20 samples 3 bins deep, and a loose start whose first sample reaches 6 bins: bins 4-6 hold
  // grains in 1 of 21 columns (under a tenth), so the plot shows 3.
  std::vector<std::vector<double>> cols(20, {0.4, 0.5, 0.2, -1, -1, -1});
  cols.insert(cols.begin(), {0.5, 0.5, 0.5, 0.5, 0.5, 0.5});
  EXPECT_EQ(gc::radial_bins_in_use(cols), 3u);
  cols[5][3] = cols[6][3] = 0.1;  // 3 of 21 columns reach bin 4: shown
  EXPECT_EQ(gc::radial_bins_in_use(cols), 4u);
  EXPECT_EQ(gc::radial_bins_in_use({{-1, -1}}), 1u);  // nothing: one bin, never none
}

namespace {

bool decodes_as_png(const fs::path& file, int& width, int& height) {
  png_image image;
  std::memset(&image, 0, sizeof image);
  image.version = PNG_IMAGE_VERSION;
  if (!png_image_begin_read_from_file(&image, file.c_str())) return false;
  width = static_cast<int>(image.width);
  height = static_cast<int>(image.height);
  png_image_free(&image);
  return true;
}

}  // namespace

TEST(ClientPlots, WritesThePictures) {
  gc::PlotData d;
  d.title = "test";
  d.drum_length = 30;
  for (int i = 0; i < 20; ++i) {
    std::vector<double> axial(12, i < 10 ? 0.6 : 0.3), radial(5 + i % 3, 0.5);
    axial[0] = -1;
    d.add_sample(0.5 * i, 0.01 * i, 0.2 - 0.01 * i, axial, radial);
  }
  d.surface = grancyl::SurfaceProfile{{-1, 0, 1}, {0.5, 1, 1.5}, {0.2, 0.7, 1.2}};
  const fs::path dir = fs::path(::testing::TempDir()) / "grancyl_client_plots";
  fs::remove_all(dir);
  const auto files = gc::write_plots(d, dir);
  ASSERT_EQ(files.size(), 4u);
  for (const char* name :
       {"axial_spacetime.png", "radial_spacetime.png", "segregation.png", "surface_profile.png"}) {
    int w = 0, h = 0;
    EXPECT_TRUE(decodes_as_png(dir / name, w, h)) << name;
    EXPECT_GT(w, 100);
    EXPECT_GT(h, 100);
  }
  fs::remove_all(dir);
  d.surface.reset();
  d.axial.assign(d.axial.size(), {});
  EXPECT_EQ(gc::write_plots(d, dir).size(), 2u);  // no axial data, no surface: skipped
  fs::remove_all(dir);
}

// ---- frames that come in parts (StreamSnapshots splits frames over max_message_bytes)

namespace {

// Plays back a list of messages as a StreamSnapshots reader would.
class ScriptedFrames : public grpc::ClientReaderInterface<grancyl::v1::Frame> {
 public:
  explicit ScriptedFrames(std::vector<grancyl::v1::Frame> m) : messages_(std::move(m)) {}
  bool Read(grancyl::v1::Frame* f) override {
    if (next_ == messages_.size()) return false;
    *f = messages_[next_++];
    return true;
  }
  bool NextMessageSize(uint32_t* size) override {
    *size = next_ < messages_.size() ? static_cast<uint32_t>(messages_[next_].ByteSizeLong()) : 0;
    return next_ < messages_.size();
  }
  grpc::Status Finish() override { return grpc::Status::OK; }
  void WaitForInitialMetadata() override {}

 private:
  std::vector<grancyl::v1::Frame> messages_;
  std::size_t next_ = 0;
};

grancyl::v1::Frame frame_part(std::int64_t step, std::uint32_t part, std::uint32_t parts,
                              std::vector<std::uint32_t> ids) {
  grancyl::v1::Frame f;
  f.set_step(step);
  f.set_part(part);
  f.set_parts(parts);
  f.set_total_particles(100);
  for (const std::uint32_t id : ids) {
    f.add_id(id);
    f.mutable_species()->push_back(static_cast<char>(id % 2));
    f.add_diameter(id % 2 ? 1.8f : 1.0f);
    f.add_x(static_cast<float>(id));
    f.add_y(0.5f * static_cast<float>(id));
    f.add_z(2.0f);
    f.add_vx(-static_cast<float>(id));
    f.add_vy(0.25f);
    f.add_vz(3.0f * static_cast<float>(id));
  }
  return f;
}

// The same as uint16 positions: x y z of particle id are id, 2 id, 3 id.
grancyl::v1::Frame u16_part(std::int64_t step, std::uint32_t part, std::uint32_t parts,
                            std::vector<std::uint32_t> ids) {
  grancyl::v1::Frame f = frame_part(step, part, parts, ids);
  f.clear_x();
  f.clear_y();
  f.clear_z();
  f.set_encoding(grancyl::v1::POSITION_ENCODING_UINT16);
  f.mutable_quant_scale()->set_x(1);
  f.mutable_quant_scale()->set_y(1);
  f.mutable_quant_scale()->set_z(1);
  for (const std::uint32_t id : ids)
    for (const std::uint32_t q : {id, 2 * id, 3 * id}) {
      f.mutable_xyz_u16()->push_back(static_cast<char>(q & 0xff));
      f.mutable_xyz_u16()->push_back(static_cast<char>(q >> 8));
    }
  return f;
}

}  // namespace

TEST(FrameParts, TheClientJoinsTheParts) {
  ScriptedFrames r({frame_part(10, 0, 3, {1, 2}), frame_part(10, 1, 3, {3}),
                    frame_part(10, 2, 3, {4, 5, 6}), frame_part(20, 0, 1, {9})});
  grancyl::v1::Frame f;
  ASSERT_TRUE(gc::read_whole_frame(r, &f));
  EXPECT_EQ(f.step(), 10);
  EXPECT_EQ(f.parts(), 1u);
  ASSERT_EQ(f.id_size(), 6);
  for (int k = 0; k < 6; ++k) {
    EXPECT_EQ(f.id(k), static_cast<std::uint32_t>(k + 1));
    EXPECT_EQ(f.x(k), static_cast<float>(k + 1));
  }
  EXPECT_EQ(f.species().size(), 6u);
  // The joined frame decodes as a whole one would: every per-particle field in order.
  const gc::DecodedFrame d = gc::decode_frame(f);
  ASSERT_EQ(d.frame.id.size(), 6u);
  for (std::size_t k = 0; k < 6; ++k) {
    const double id = static_cast<double>(k + 1);
    EXPECT_EQ(d.frame.species[k], (k + 1) % 2);
    EXPECT_DOUBLE_EQ(d.frame.diameter[k], (k + 1) % 2 ? 1.8f : 1.0f);
    EXPECT_DOUBLE_EQ(d.frame.y[k], 0.5 * id);
    EXPECT_DOUBLE_EQ(d.frame.vx[k], -id);
    EXPECT_DOUBLE_EQ(d.frame.vz[k], 3.0 * id);
  }
  // A whole frame (one part, or a server that sends no part fields) is taken as it is.
  ASSERT_TRUE(gc::read_whole_frame(r, &f));
  EXPECT_EQ(f.step(), 20);
  EXPECT_EQ(f.id_size(), 1);
  EXPECT_FALSE(gc::read_whole_frame(r, &f));
  ScriptedFrames old({frame_part(30, 0, 0, {1, 2, 3})});
  ASSERT_TRUE(gc::read_whole_frame(old, &f));
  EXPECT_EQ(f.id_size(), 3);
  // uint16 positions are joined too.
  ScriptedFrames u16({u16_part(40, 0, 2, {1, 2}), u16_part(40, 1, 2, {300})});
  ASSERT_TRUE(gc::read_whole_frame(u16, &f));
  const gc::DecodedFrame q = gc::decode_frame(f);
  ASSERT_EQ(q.frame.id.size(), 3u);
  EXPECT_NEAR(q.frame.x[2], 300.0, 1e-9);
  EXPECT_NEAR(q.frame.z[2], 900.0, 1e-9);
  EXPECT_NEAR(q.frame.y[1], 4.0, 1e-9);
}

TEST(FrameParts, PartsOutOfOrderOrOfAnotherFrameAreAServerError) {
  auto fails = [](std::vector<grancyl::v1::Frame> m) {
    ScriptedFrames r(std::move(m));
    grancyl::v1::Frame f;
    try {
      gc::read_whole_frame(r, &f);
    } catch (const gc::ClientError& e) {
      return e.code() == gc::ExitCode::kServer;
    }
    return false;
  };
  EXPECT_TRUE(fails({frame_part(10, 1, 2, {1})}));                             // no part 0
  EXPECT_TRUE(fails({frame_part(10, 0, 3, {1}), frame_part(10, 2, 3, {2})}));  // part 1 missing
  EXPECT_TRUE(fails({frame_part(10, 0, 2, {1}), frame_part(11, 1, 2, {2})}));  // another step
  EXPECT_TRUE(fails({frame_part(10, 0, 2, {1}), frame_part(10, 1, 3, {2})}));  // another count
  EXPECT_TRUE(fails({frame_part(10, 0, 2, {1}), u16_part(10, 1, 2, {2})}));    // encoding
  // Cut off between parts: no frame, and the stream's status says why.
  ScriptedFrames cut({frame_part(10, 0, 2, {1})});
  grancyl::v1::Frame f;
  EXPECT_FALSE(gc::read_whole_frame(cut, &f));
}
