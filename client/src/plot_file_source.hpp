// `plot --file`: PlotData from a run's time-series file, and optionally the surface profile
// averaged over the frames of an H5MD snapshot file. Needs grancyl_io; without it, both
// throw ClientError(kUsage) saying so.
#pragma once

#include <string>

#include "plot_data.hpp"

namespace grancyl::client {

PlotData plot_data_from_file(const std::string& timeseries_file, const std::string& snapshot_file);

}  // namespace grancyl::client
