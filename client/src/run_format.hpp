// Human-readable and JSON renderings of runs, samples and events.
#pragma once

#include <google/protobuf/message.h>
#include <google/protobuf/timestamp.pb.h>

#include <optional>
#include <string>
#include <vector>

#include "grancyl/v1/grancyl.pb.h"

namespace grancyl::client {

// "running" for RUN_STATE_RUNNING; "checkpoint" for EVENT_KIND_CHECKPOINT.
std::string state_name(grancyl::v1::RunState state);
std::string event_kind_name(grancyl::v1::EventKind kind);
// "running" or "RUN_STATE_RUNNING" (any case) to the enum; nullopt if no such state.
std::optional<grancyl::v1::RunState> parse_state(const std::string& name);
bool is_terminal(grancyl::v1::RunState state);

// "1h02m", "3m05s", "42s"; "-" for a negative (unknown) duration, ">100y" past a century.
std::string format_duration(double seconds);
// "3.21M" style with an SI prefix, three significant digits.
std::string format_si(double value);
// "2024-05-01 12:00:03" (UTC); "-" if unset.
std::string format_time(const google::protobuf::Timestamp& t);

// One JSON object on one line (field names as in the .proto, enums by name, defaults shown).
std::string to_json(const google::protobuf::Message& message);

// `list`: a header line and one aligned line per run.
std::vector<std::string> run_table(const std::vector<grancyl::v1::RunInfo>& runs);
// `status`: "key: value" lines.
std::vector<std::string> run_details(const grancyl::v1::RunInfo& run);
// `status`: the segregation so far, "key: value" lines as run_details: the newest sample's
// S_a, S_r and band count, and the S_r peak (the paper's early radial segregation: its height,
// sign and time). Nothing for no samples.
std::vector<std::string> segregation_details(const std::vector<grancyl::v1::Sample>& samples);
// One line for a control command: "r1: paused at revolution 12.5 (step 2500)".
std::string run_summary(const grancyl::v1::RunInfo& run);
// `events`: "   3  2024-05-01 12:00:03  checkpoint  rev 10.00  step 2000  ckpt/000002000.h5"
std::string event_line(const grancyl::v1::Event& event);

}  // namespace grancyl::client
