#include "progress.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "run_format.hpp"

namespace grancyl::client {

void EtaEstimator::add(double wall_seconds, double revolutions) {
  points_.emplace_back(wall_seconds, revolutions);
  while (points_.size() > window_) points_.pop_front();
}

double EtaEstimator::eta_seconds() const {
  if (points_.size() >= 2) {
    const auto& [t0, r0] = points_.front();
    const auto& [t1, r1] = points_.back();
    if (r1 >= planned_) return 0;
    if (t1 > t0 && r1 > r0) return (planned_ - r1) * (t1 - t0) / (r1 - r0);
  }
  return server_eta_;
}

SampleView view_of(const grancyl::v1::Sample& s, double planned, double eta_seconds) {
  return {s.revolutions(), planned, s.s_a(), s.s_r(), s.particle_steps_per_second(), eta_seconds};
}

namespace {

std::string numbers(const SampleView& v, int rev_decimals, int s_decimals, bool throughput = true) {
  const std::string speed = throughput ? format_si(v.throughput) + " p-steps/s  " : "";
  char buf[256];
  std::snprintf(buf, sizeof buf, "rev %.*f/%.*f  S_a %.*f  S_r %.*f  %sETA %s", rev_decimals,
                v.revolutions, rev_decimals, v.planned, s_decimals, v.s_a, s_decimals, v.s_r,
                speed.c_str(), format_duration(v.eta_seconds).c_str());
  return buf;
}

}  // namespace

std::string sample_line(const SampleView& v) {
  return numbers(v, 2, 4);
}

std::string progress_bar_line(const SampleView& v, int columns) {
  const double fraction = v.planned > 0 ? std::clamp(v.revolutions / v.planned, 0.0, 1.0) : 0.0;
  char pct[16];
  std::snprintf(pct, sizeof pct, "%5.1f%%", 100 * fraction);
  const std::string tail = std::string("  ") + pct + "  " + numbers(v, 1, 3);
  const int room = columns - 2 - static_cast<int>(tail.size());
  if (columns <= 0 || room >= 10) {
    const int cells = std::clamp(room, 10, 40);
    const int filled = static_cast<int>(std::floor(fraction * cells));
    std::string line(1, '[');
    line.append(static_cast<std::size_t>(filled), '#');
    line.append(static_cast<std::size_t>(cells - filled), '.');
    line += ']';
    return line + tail;
  }
  // A narrow terminal gives up the bar, then the throughput, before cutting anything: the ETA
  // at the end is what people watch.
  std::string line = pct + std::string("  ") + numbers(v, 1, 3);
  if (static_cast<int>(line.size()) > columns)
    line = pct + std::string("  ") + numbers(v, 1, 3, false);
  if (static_cast<int>(line.size()) > columns) line.resize(columns);
  return line;
}

}  // namespace grancyl::client
