// What `watch` (and `submit --wait`) print per sample: a plain line for logs and pipes, or a
// progress bar redrawn in place on a terminal; and the ETA they show.
#pragma once

#include <cstddef>
#include <deque>
#include <string>
#include <utility>

#include "grancyl/v1/grancyl.pb.h"

namespace grancyl::client {

// Remaining wall time from the rate revolutions have advanced over the last few live samples;
// until two have been seen, the server's estimate.
class EtaEstimator {
 public:
  explicit EtaEstimator(double planned_revolutions, std::size_t window = 10)
      : planned_(planned_revolutions), window_(window) {}
  void set_server_estimate(double seconds) { server_eta_ = seconds; }
  // A sample that arrived `wall_seconds` into the watch (any fixed origin).
  void add(double wall_seconds, double revolutions);
  double eta_seconds() const;  // -1 if unknown

 private:
  double planned_;
  std::size_t window_;
  double server_eta_ = -1;
  std::deque<std::pair<double, double>> points_;  // (wall seconds, revolutions)
};

struct SampleView {
  double revolutions = 0, planned = 0, s_a = 0, s_r = 0, throughput = 0, eta_seconds = -1;
};
SampleView view_of(const grancyl::v1::Sample& s, double planned, double eta_seconds);

// "rev 12.50/270.00  S_a 0.4123  S_r 0.0512  3.21M p-steps/s  ETA 1h02m"
std::string sample_line(const SampleView& v);
// "[#########...........]  45.2%  rev 122.0/270.0  S_a 0.412  S_r 0.051  3.2M p-steps/s  ETA
// 12m03s" fitted to `columns` characters (the bar shrinks first; never below 10 cells).
std::string progress_bar_line(const SampleView& v, int columns);

}  // namespace grancyl::client
