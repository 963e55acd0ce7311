#include "proto_convert.hpp"

#include <cmath>
#include <cstring>

#include "ids.hpp"

namespace grancyl::server {
namespace v1 = grancyl::v1;
namespace {

void set_time(std::int64_t ms, google::protobuf::Timestamp* t) {
  t->set_seconds(ms / 1000);
  t->set_nanos(static_cast<std::int32_t>((ms % 1000) * 1'000'000));
}

static_assert(static_cast<int>(RunState::kFailed) == v1::RUN_STATE_FAILED);
static_assert(static_cast<int>(RunState::kSubmitted) == v1::RUN_STATE_SUBMITTED);
static_assert(static_cast<int>(EventType::kSteered) == v1::EVENT_KIND_STEERED);
static_assert(static_cast<int>(EventType::kCancelled) == v1::EVENT_KIND_CANCELLED);
static_assert(static_cast<int>(ArtifactType::kOther) == v1::ARTIFACT_KIND_OTHER);

}  // namespace

grpc::Status to_status(const ServiceError& e) {
  grpc::StatusCode c = grpc::StatusCode::INTERNAL;
  switch (e.code()) {
    case ErrorCode::kNotFound:
      c = grpc::StatusCode::NOT_FOUND;
      break;
    case ErrorCode::kInvalidArgument:
      c = grpc::StatusCode::INVALID_ARGUMENT;
      break;
    case ErrorCode::kAlreadyExists:
      c = grpc::StatusCode::ALREADY_EXISTS;
      break;
    case ErrorCode::kFailedPrecondition:
      c = grpc::StatusCode::FAILED_PRECONDITION;
      break;
    case ErrorCode::kResourceExhausted:
      c = grpc::StatusCode::RESOURCE_EXHAUSTED;
      break;
    case ErrorCode::kOutOfRange:
      c = grpc::StatusCode::OUT_OF_RANGE;
      break;
    case ErrorCode::kUnavailable:
      c = grpc::StatusCode::UNAVAILABLE;
      break;
    case ErrorCode::kDeadlineExceeded:
      c = grpc::StatusCode::DEADLINE_EXCEEDED;
      break;
    case ErrorCode::kAborted:
      c = grpc::StatusCode::ABORTED;
      break;
    case ErrorCode::kInternal:
      c = grpc::StatusCode::INTERNAL;
      break;
  }
  return {c, e.what()};
}

v1::RunState to_proto(RunState s) {
  return static_cast<v1::RunState>(static_cast<int>(s));
}

RunState from_proto(v1::RunState s) {
  if (auto r = run_state_from_int(static_cast<int>(s))) return *r;
  throw ServiceError(ErrorCode::kInvalidArgument, "states: unknown run state " + std::to_string(s));
}

void to_proto(const RunView& v, bool include_scene, v1::RunInfo* out) {
  const RunRecord& r = v.record;
  out->set_run_id(r.run_id);
  out->set_name(r.name);
  out->set_state(to_proto(r.state));
  out->set_step(r.step);
  out->set_revolutions_done(r.revolutions_done);
  out->set_revolutions_planned(r.revolutions_planned);
  out->set_particle_steps_per_second(v.particle_steps_per_second);
  out->set_eta_seconds(v.eta_seconds);
  out->set_particle_count(r.particle_count);
  out->set_omega(r.omega);
  out->set_threads(r.threads);
  if (r.created_ms) set_time(r.created_ms, out->mutable_created_at());
  if (r.started_ms) set_time(r.started_ms, out->mutable_started_at());
  if (r.finished_ms) set_time(r.finished_ms, out->mutable_finished_at());
  out->set_last_error(r.last_error);
  out->set_latest_checkpoint(r.latest_checkpoint);
  out->set_queue_position(v.queue_position);
  out->set_final_state_digest(r.final_digest);
  if (include_scene) out->set_scene_toml(r.scene_toml);
  out->set_samples(v.samples);
  out->set_last_event_seq(v.last_event_seq);
}

void to_proto(const Sample& s, bool with_profiles, v1::Sample* out) {
  out->set_step(s.step);
  out->set_time(s.time);
  out->set_revolutions(s.revolutions);
  out->set_s_a(s.s_a);
  out->set_s_r(s.s_r);
  out->set_kinetic_energy(s.kinetic_energy);
  out->set_bands(s.bands);
  out->set_particle_steps_per_second(s.particle_steps_per_second);
  if (with_profiles) {
    out->mutable_axial_profile()->Add(s.axial_profile.begin(), s.axial_profile.end());
    out->mutable_radial_profile()->Add(s.radial_profile.begin(), s.radial_profile.end());
  }
}

void to_proto(const EventRecord& e, v1::Event* out) {
  out->set_seq(e.seq);
  out->set_kind(static_cast<v1::EventKind>(static_cast<int>(e.type)));
  out->set_step(e.step);
  out->set_revolutions(e.revolutions);
  out->set_message(e.message);
  set_time(e.time_ms, out->mutable_time());
  out->set_state(to_proto(e.state));
}

void to_proto(const ArtifactInfo& a, v1::Artifact* out) {
  out->set_name(a.name);
  out->set_kind(static_cast<v1::ArtifactKind>(static_cast<int>(a.type)));
  out->set_size_bytes(a.size);
  out->mutable_modified()->set_seconds(a.mtime_ns / 1'000'000'000);
  out->mutable_modified()->set_nanos(static_cast<std::int32_t>(a.mtime_ns % 1'000'000'000));
  out->set_etag(a.etag);
}

FrameSelection selection_from(const v1::StreamSnapshotsRequest& req) {
  auto invalid = [](const std::string& m) { return ServiceError(ErrorCode::kInvalidArgument, m); };
  FrameSelection sel;
  if (!std::isfinite(req.fraction()) || req.fraction() < 0 || req.fraction() > 1)
    throw invalid("fraction = " + std::to_string(req.fraction()) +
                  ": allowed range [0, 1] (0: all)");
  sel.fraction = req.fraction() == 0 ? 1.0 : req.fraction();
  for (int s : req.species()) {
    if (s != v1::SPECIES_SMALL && s != v1::SPECIES_BIG)
      throw invalid("species: unknown species " + std::to_string(s));
    sel.species.push_back(static_cast<std::uint8_t>(s));
  }
  if (req.has_slab()) {
    const double lo = req.slab().z_min(), hi = req.slab().z_max();
    if (!std::isfinite(lo) || !std::isfinite(hi) || lo > hi)
      throw invalid("slab: z_min and z_max must be finite with z_min <= z_max");
    sel.slab = std::make_pair(lo, hi);
  }
  sel.ids.assign(req.particle_ids().begin(), req.particle_ids().end());
  sel.visible_only = req.visible_only();
  if (!std::isfinite(req.max_frames_per_second()) || req.max_frames_per_second() < 0)
    throw invalid("max_frames_per_second: must be >= 0 (0: server default)");
  if (req.max_frames() < 0) throw invalid("max_frames: must be >= 0 (0: no limit)");
  if (req.encoding() != v1::POSITION_ENCODING_FLOAT32 &&
      req.encoding() != v1::POSITION_ENCODING_UINT16)
    throw invalid("encoding: unknown position encoding");
  return sel;
}

void encode_frame(const Frame& f, const std::vector<std::uint32_t>& idx,
                  v1::PositionEncoding encoding, bool include_velocities, v1::Frame* out) {
  out->set_step(f.step);
  out->set_time(f.time);
  out->set_revolutions(f.revolutions);
  out->set_total_particles(static_cast<std::uint32_t>(f.id.size()));
  out->set_encoding(encoding);
  auto* ids = out->mutable_id();
  auto* diam = out->mutable_diameter();
  ids->Reserve(static_cast<int>(idx.size()));
  diam->Reserve(static_cast<int>(idx.size()));
  std::string species(idx.size(), '\0');
  for (std::size_t k = 0; k < idx.size(); ++k) {
    const std::uint32_t i = idx[k];
    ids->Add(f.id[i]);
    diam->Add(f.diameter[i]);
    species[k] = static_cast<char>(f.species[i]);
  }
  out->set_species(std::move(species));
  if (encoding == v1::POSITION_ENCODING_UINT16) {
    const QuantisedPositions q = quantise_positions(f, idx);
    std::string bytes(q.xyz.size() * 2, '\0');
    for (std::size_t k = 0; k < q.xyz.size(); ++k) {  // little-endian on the wire
      bytes[2 * k] = static_cast<char>(q.xyz[k] & 0xff);
      bytes[2 * k + 1] = static_cast<char>(q.xyz[k] >> 8);
    }
    out->set_xyz_u16(std::move(bytes));
    out->mutable_quant_origin()->set_x(q.origin[0]);
    out->mutable_quant_origin()->set_y(q.origin[1]);
    out->mutable_quant_origin()->set_z(q.origin[2]);
    out->mutable_quant_scale()->set_x(q.scale[0]);
    out->mutable_quant_scale()->set_y(q.scale[1]);
    out->mutable_quant_scale()->set_z(q.scale[2]);
  } else {
    for (std::uint32_t i : idx) {
      out->add_x(f.x[i]);
      out->add_y(f.y[i]);
      out->add_z(f.z[i]);
    }
  }
  if (include_velocities) {
    for (std::uint32_t i : idx) {
      out->add_vx(i < f.vx.size() ? f.vx[i] : 0.0f);
      out->add_vy(i < f.vy.size() ? f.vy[i] : 0.0f);
      out->add_vz(i < f.vz.size() ? f.vz[i] : 0.0f);
    }
  }
}

void require_run_id(const std::string& id) {
  if (auto why = check_run_id(id))
    throw ServiceError(ErrorCode::kInvalidArgument, "run_id: " + *why);
}

}  // namespace grancyl::server
