#include "run_format.hpp"

#include <google/protobuf/util/json_util.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <ctime>

namespace grancyl::client {

namespace v1 = grancyl::v1;

namespace {

std::string lower_suffix(const std::string& enum_name, std::string_view prefix) {
  std::string s = enum_name.rfind(prefix, 0) == 0 ? enum_name.substr(prefix.size()) : enum_name;
  std::transform(s.begin(), s.end(), s.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

std::string fixed(double v, int decimals) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

std::string pad_right(std::string s, std::size_t width) {
  if (s.size() < width) s.append(width - s.size(), ' ');
  return s;
}

std::string progress_text(const v1::RunInfo& r) {
  return fixed(r.revolutions_done(), 1) + "/" + fixed(r.revolutions_planned(), 1);
}

std::string percent_text(const v1::RunInfo& r) {
  if (r.revolutions_planned() <= 0) return "-";
  return fixed(100.0 * std::min(1.0, r.revolutions_done() / r.revolutions_planned()), 1) + "%";
}

}  // namespace

std::string state_name(v1::RunState state) {
  return lower_suffix(v1::RunState_Name(state), "RUN_STATE_");
}

std::string event_kind_name(v1::EventKind kind) {
  return lower_suffix(v1::EventKind_Name(kind), "EVENT_KIND_");
}

std::optional<v1::RunState> parse_state(const std::string& name) {
  std::string upper = name;
  std::transform(upper.begin(), upper.end(), upper.begin(),
                 [](unsigned char c) { return static_cast<char>(std::toupper(c)); });
  if (upper.rfind("RUN_STATE_", 0) != 0) upper = "RUN_STATE_" + upper;
  v1::RunState state;
  if (!v1::RunState_Parse(upper, &state) || state == v1::RUN_STATE_UNSPECIFIED) return {};
  return state;
}

bool is_terminal(v1::RunState state) {
  return state == v1::RUN_STATE_FINISHED || state == v1::RUN_STATE_CANCELLED ||
         state == v1::RUN_STATE_FAILED;
}

std::string format_duration(double seconds) {
  if (!(seconds >= 0) || !std::isfinite(seconds)) return "-";
  // Past a century (a drum steered almost to rest) llround would overflow.
  if (seconds > 100 * 365.25 * 86400) return ">100y";
  const auto total = static_cast<long long>(std::llround(seconds));
  const long long d = total / 86400, h = total / 3600 % 24, m = total / 60 % 60, s = total % 60;
  char buf[64];
  if (d > 0)
    std::snprintf(buf, sizeof buf, "%lldd%02lldh", d, h);
  else if (h > 0)
    std::snprintf(buf, sizeof buf, "%lldh%02lldm", h, m);
  else if (m > 0)
    std::snprintf(buf, sizeof buf, "%lldm%02llds", m, s);
  else
    std::snprintf(buf, sizeof buf, "%llds", s);
  return buf;
}

std::string format_si(double value) {
  if (!std::isfinite(value)) return "-";
  static constexpr const char* kPrefix[] = {"", "k", "M", "G", "T", "P"};
  int p = 0;
  double v = value;
  while (std::abs(v) >= 999.5 && p < 5) v /= 1000, ++p;
  char buf[64];
  const int decimals = std::abs(v) >= 99.95 ? 0 : std::abs(v) >= 9.995 ? 1 : 2;
  std::snprintf(buf, sizeof buf, "%.*f%s", p == 0 && v == std::floor(v) ? 0 : decimals, v,
                kPrefix[p]);
  return buf;
}

std::string format_time(const google::protobuf::Timestamp& t) {
  if (t.seconds() == 0 && t.nanos() == 0) return "-";
  const std::time_t secs = static_cast<std::time_t>(t.seconds());
  std::tm tm{};
  gmtime_r(&secs, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%d %H:%M:%S", &tm);
  return buf;
}

std::string to_json(const google::protobuf::Message& message) {
  google::protobuf::util::JsonPrintOptions o;
  o.add_whitespace = false;
  o.always_print_primitive_fields = true;
  o.preserve_proto_field_names = true;
  std::string out;
  if (!google::protobuf::util::MessageToJsonString(message, &out, o).ok()) return "{}";
  return out;
}

std::vector<std::string> run_table(const std::vector<v1::RunInfo>& runs) {
  std::size_t w_id = 6, w_name = 4;
  for (const auto& r : runs) {
    w_id = std::max(w_id, r.run_id().size());
    w_name = std::max(w_name, std::min<std::size_t>(r.name().size(), 32));
  }
  auto row = [&](const std::string& id, const std::string& name, const std::string& state,
                 const std::string& revs, const std::string& pct, const std::string& eta) {
    return pad_right(id, w_id + 2) + pad_right(name.substr(0, 32), w_name + 2) +
           pad_right(state, 13) + pad_right(revs, 17) + pad_right(pct, 8) + eta;
  };
  std::vector<std::string> lines{row("RUN ID", "NAME", "STATE", "REVOLUTIONS", "DONE", "ETA")};
  for (const auto& r : runs)
    lines.push_back(
        row(r.run_id(), r.name().empty() ? "-" : r.name(), state_name(r.state()), progress_text(r),
            percent_text(r),
            r.state() == v1::RUN_STATE_RUNNING ? format_duration(r.eta_seconds()) : "-"));
  // Trailing spaces of the last column's padding are not wanted.
  for (auto& l : lines) l.erase(l.find_last_not_of(' ') + 1);
  return lines;
}

std::vector<std::string> run_details(const v1::RunInfo& r) {
  std::vector<std::string> l;
  auto add = [&](const std::string& key, const std::string& value) {
    l.push_back(pad_right(key + ":", 20) + value);
  };
  add("run", r.run_id());
  add("name", r.name().empty() ? "-" : r.name());
  std::string state = state_name(r.state());
  if (r.state() == v1::RUN_STATE_QUEUED && r.queue_position() > 0)
    state += " (position " + std::to_string(r.queue_position()) + ")";
  add("state", state);
  add("revolutions", progress_text(r) + " (" + percent_text(r) + ")");
  add("step", std::to_string(r.step()));
  add("particles", std::to_string(r.particle_count()));
  // A drum steered almost to rest is not "0.0000".
  const bool tiny = r.omega() != 0 && std::abs(r.omega()) < 1e-3;
  char omega[64];
  std::snprintf(omega, sizeof omega, "%.4g", r.omega());
  add("omega", (tiny ? std::string(omega) : fixed(r.omega(), 4)) + " rad/MD time");
  add("threads", std::to_string(r.threads()));
  add("throughput", format_si(r.particle_steps_per_second()) + " particle-steps/s");
  add("eta", r.state() == v1::RUN_STATE_RUNNING ? format_duration(r.eta_seconds()) : "-");
  add("samples", std::to_string(r.samples()));
  add("events", std::to_string(r.last_event_seq()));
  add("created", format_time(r.created_at()));
  add("started", format_time(r.started_at()));
  add("finished", format_time(r.finished_at()));
  add("latest checkpoint", r.latest_checkpoint().empty() ? "-" : r.latest_checkpoint());
  if (!r.final_state_digest().empty()) add("final state sha256", r.final_state_digest());
  if (!r.last_error().empty()) add("error", r.last_error());
  return l;
}

std::vector<std::string> segregation_details(const std::vector<v1::Sample>& samples) {
  if (samples.empty()) return {};
  std::vector<std::string> l;
  auto add = [&](const std::string& key, const std::string& value) {
    l.push_back(pad_right(key + ":", 20) + value);
  };
  const auto signed_fixed = [](double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%+.4f", v);
    return std::string(buf);
  };
  const v1::Sample& last = samples.back();
  add("S_a, S_r", fixed(last.s_a(), 4) + ", " + signed_fixed(last.s_r()) + " at revolution " +
                      fixed(last.revolutions(), 2) + " (" + std::to_string(last.bands()) +
                      (last.bands() == 1 ? " band)" : " bands)"));
  // The largest |S_r|: a core of small grains (+) or an inverted one (-).
  const auto peak = std::max_element(
      samples.begin(), samples.end(),
      [](const auto& a, const auto& b) { return std::abs(a.s_r()) < std::abs(b.s_r()); });
  add("S_r peak", signed_fixed(peak->s_r()) + " at revolution " + fixed(peak->revolutions(), 2));
  return l;
}

std::string run_summary(const v1::RunInfo& r) {
  std::string s = r.run_id() + ": " + state_name(r.state());
  if (r.state() == v1::RUN_STATE_QUEUED && r.queue_position() > 0)
    s += " (queue position " + std::to_string(r.queue_position()) + ")";
  s += " at revolution " + fixed(r.revolutions_done(), 2) + " of " +
       fixed(r.revolutions_planned(), 2) + " (step " + std::to_string(r.step()) + ")";
  if (!r.latest_checkpoint().empty()) s += ", checkpoint " + r.latest_checkpoint();
  if (!r.last_error().empty()) s += ": " + r.last_error();
  return s;
}

std::string event_line(const v1::Event& e) {
  char seq[32];
  std::snprintf(seq, sizeof seq, "%5lld", static_cast<long long>(e.seq()));
  std::string line = std::string(seq) + "  " + format_time(e.time()) + "  " +
                     pad_right(event_kind_name(e.kind()), 13) + "rev " +
                     pad_right(fixed(e.revolutions(), 2), 9) + "step " +
                     pad_right(std::to_string(e.step()), 10);
  line += e.message();
  line.erase(line.find_last_not_of(' ') + 1);
  return line;
}

}  // namespace grancyl::client
