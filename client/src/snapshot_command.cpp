// snapshot ID --out FILE: the run's newest particle frame as an H5MD file.
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <system_error>

#include "commands.hpp"
#include "exit_codes.hpp"
#include "frame_decode.hpp"
#include "grancyl/io/h5md.hpp"
#include "interrupt.hpp"
#include "json_text.hpp"
#include "run_format.hpp"
#include "scene_geometry.hpp"
#include "snapshot_request.hpp"

namespace grancyl::client {

namespace v1 = grancyl::v1;

namespace {

// What the file says it holds. The server already filtered the frame; a single species or
// slab filter is named as such, anything else as the list of ids received.
io::Selection selection_for(const SnapshotArgs& a, const Frame& f) {
  const int filters = a.fraction.has_value() + !a.species.empty() + !a.slab.empty();
  if (filters == 0) return io::Selection::all();
  if (filters == 1 && !a.species.empty()) return io::Selection::of_species(a.species == "big");
  if (filters == 1 && !a.slab.empty()) {
    const auto [z0, z1] = parse_slab(a.slab);
    return io::Selection::axial_slab(z0, z1);
  }
  // Several filters (or a fraction, which the server draws by id): the ids received, with
  // what chose them.
  io::Selection sel = io::Selection::id_list(f.id);
  std::string what;
  auto add = [&what](const std::string& part) { what += (what.empty() ? "" : ", ") + part; };
  if (a.fraction) {
    char text[32];
    std::snprintf(text, sizeof text, "%g", *a.fraction);
    add(std::string("fraction ") + text);
  }
  if (!a.species.empty()) add("species " + a.species);
  if (!a.slab.empty())
    add("axial slab z in [" + a.slab.substr(0, a.slab.find(':')) + ", " +
        a.slab.substr(a.slab.find(':') + 1) + "] at the frame");
  sel.note = "chosen by grancyld as " + what;
  return sel;
}

// Refuses an output that cannot be written before waiting for a frame (which, on a queued
// run, may take long).
void check_writable(const std::string& out_file) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::absolute(fs::path(out_file)).parent_path();
  std::error_code ec;
  if (!fs::is_directory(dir, ec))
    throw ClientError(ExitCode::kUsage,
                      "cannot write " + out_file + ": no directory " + dir.string());
  if (::access(dir.c_str(), W_OK) != 0)
    throw ClientError(ExitCode::kUsage, "cannot write " + out_file + ": directory " + dir.string() +
                                            " is not writable");
  if (fs::is_directory(fs::path(out_file), ec))
    throw ClientError(ExitCode::kUsage,
                      "cannot write " + out_file + ": it is a directory; give a file name");
}

}  // namespace

int snapshot_command(Connection& c, const SnapshotArgs& a) {
  const v1::StreamSnapshotsRequest req = snapshot_request(a);
  check_writable(a.out_file);
  v1::RunInfo info;
  {
    v1::GetRunRequest get;
    get.set_run_id(a.run_id);
    get.set_include_scene(true);
    auto ctx = c.call_context();
    c.check(c.stub().GetRun(ctx.get(), get, &info), "get run " + a.run_id);
  }
  SceneGeometry geometry;  // what the file records of the drum: b and periodic from the scene
  try {
    geometry = scene_geometry(info.scene_toml());
  } catch (const std::exception& e) {
    throw ClientError(ExitCode::kServer, std::string("cannot use the run's scene: ") + e.what());
  }

  if (info.state() == v1::RUN_STATE_QUEUED)
    std::fprintf(stderr, "run %s is queued: waiting for its first frame (Ctrl-C stops)\n",
                 a.run_id.c_str());
  auto ctx = c.stream_context();
  grpc::ClientContext* raw = ctx.get();
  InterruptScope scope([raw] { raw->TryCancel(); });
  auto reader = c.stub().StreamSnapshots(ctx.get(), req);
  v1::Frame wire;
  const bool got = read_whole_frame(*reader, &wire);
  if (got) ctx->TryCancel();
  const grpc::Status status = reader->Finish();
  if (scope.interrupted() && !got) return 130;
  if (!got) {
    c.check(status, "snapshot of run " + a.run_id);
    const bool unstarted = info.state() == v1::RUN_STATE_SUBMITTED;
    throw ClientError(ExitCode::kServer,
                      "run " + a.run_id + " (" + state_name(info.state()) + ") sent no frame; " +
                          (unstarted ? "start it with `grancyl-client start " + a.run_id + "`"
                                     : "resume it or fetch its snapshot files with "
                                       "`grancyl-client fetch`"));
  }
  const DecodedFrame d = decode_frame(wire);
  if (d.frame.id.empty())
    throw ClientError(ExitCode::kServer, "no particles match the selection; widen it");
  try {
    io::H5mdOptions o;
    o.selection = selection_for(a, d.frame);
    o.velocities = !d.frame.vx.empty();
    const io::SnapshotGeometry g{d.drum_diameter, d.drum_length, geometry.periodic, geometry.b};
    io::H5mdWriter writer(a.out_file, g, o, info.scene_toml());
    writer.write(d.frame);
    writer.close();
  } catch (const std::exception& e) {
    throw ClientError(ExitCode::kUsage, std::string("cannot write the snapshot: ") + e.what());
  }
  if (a.quiet) return 0;
  if (c.options().json) {
    std::printf(
        "{\"file\":%s,\"particles\":%zu,\"total_particles\":%u,\"step\":%lld,"
        "\"revolutions\":%.17g}\n",
        json_string(a.out_file).c_str(), d.frame.id.size(), d.total_particles,
        static_cast<long long>(d.frame.step), d.frame.revolutions);
  } else {
    std::printf("wrote %s: %zu of %u particles at revolution %.2f (step %lld)\n",
                a.out_file.c_str(), d.frame.id.size(), d.total_particles, d.frame.revolutions,
                static_cast<long long>(d.frame.step));
  }
  return 0;
}

}  // namespace grancyl::client
