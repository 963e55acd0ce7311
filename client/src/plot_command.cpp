// plot ID --out DIR, plot --file timeseries.h5 --out DIR: the paper's pictures as PNG files.
#include <cstdio>

#include "commands.hpp"
#include "exit_codes.hpp"
#include "frame_decode.hpp"
#include "json_text.hpp"
#include "plot_data.hpp"
#include "plot_file_source.hpp"
#include "sample_follow.hpp"
#include "scene_geometry.hpp"

namespace grancyl::client {

namespace v1 = grancyl::v1;

namespace {

constexpr int kSamplePage = 500;

PlotData from_server(Connection& c, const std::string& id) {
  PlotData d;
  d.title = id;
  {
    v1::GetRunRequest req;
    req.set_run_id(id);
    req.set_include_scene(true);
    v1::RunInfo info;
    auto ctx = c.call_context();
    c.check(c.stub().GetRun(ctx.get(), req, &info), "get run " + id);
    try {
      const SceneGeometry g = scene_geometry(info.scene_toml());
      d.drum_length = g.drum_length;
      d.radial_bin = g.radial_bin;
    } catch (const std::exception& e) {
      std::fprintf(stderr, "warning: %s; using the default drum length\n", e.what());
    }
  }
  for_each_stored_sample(c, id, true, kSamplePage, [&](const v1::Sample& s) {
    d.add_sample(s.revolutions(), s.s_a(), s.s_r(),
                 {s.axial_profile().begin(), s.axial_profile().end()},
                 {s.radial_profile().begin(), s.radial_profile().end()});
  });

  // The surface profile needs particle positions: the newest frame, if one comes in time.
  v1::StreamSnapshotsRequest req;
  req.set_run_id(id);
  req.set_max_frames(1);
  req.set_stop_when_idle(true);
  req.set_max_message_bytes(kFramePartBytes);  // joined by read_whole_frame
  auto ctx = c.bounded_stream_context();
  auto reader = c.stub().StreamSnapshots(ctx.get(), req);
  v1::Frame wire;
  if (read_whole_frame(*reader, &wire)) {
    d.surface = surface_profile_of(decode_frame(wire));
    d.surface_frames = 1;
    ctx->TryCancel();
  }
  const grpc::Status status = reader->Finish();
  if (!d.surface) {
    if (!status.ok() && status.error_code() != grpc::StatusCode::DEADLINE_EXCEEDED)
      c.check(status, "get a frame of run " + id);
    std::fprintf(stderr, "note: no particle frame from run %s; surface profile skipped\n",
                 id.c_str());
  }
  return d;
}

}  // namespace

int plot_command(const GlobalOptions& g, const PlotArgs& a) {
  if (a.run_id.empty() == a.file.empty())
    throw ClientError(ExitCode::kUsage, "plot: give either a run ID or --file TIMESERIES.h5");
  if (!a.snapshot_file.empty() && a.file.empty())
    throw ClientError(ExitCode::kUsage, "plot: --snapshot goes with --file");
  PlotData d;
  if (!a.file.empty()) {
    d = plot_data_from_file(a.file, a.snapshot_file);
  } else {
    Connection c(g);
    d = from_server(c, a.run_id);
  }
  if (d.revolutions.empty() && !d.surface)
    throw ClientError(ExitCode::kServer, "nothing to plot: " + d.title + " has no samples yet");
  std::vector<std::filesystem::path> files;
  try {
    files = write_plots(d, a.out_dir);
  } catch (const std::exception& e) {
    throw ClientError(ExitCode::kUsage, std::string("cannot write the pictures: ") + e.what());
  }
  if (g.json) {
    std::string out = "{\"files\":[";
    for (std::size_t i = 0; i < files.size(); ++i) {
      if (i > 0) out += ',';
      out += json_string(files[i].string());
    }
    std::printf("%s]}\n", out.c_str());
  } else {
    for (const auto& f : files) std::printf("%s\n", f.c_str());
  }
  return 0;
}

}  // namespace grancyl::client
