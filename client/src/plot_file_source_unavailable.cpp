// plot --file in a build without grancyl_io's time-series reader.
#include "exit_codes.hpp"
#include "plot_file_source.hpp"

namespace grancyl::client {

PlotData plot_data_from_file(const std::string&, const std::string&) {
  throw ClientError(ExitCode::kUsage,
                    "this grancyl-client was built without HDF5 file support; plot a run on "
                    "the server with `grancyl-client plot ID --out DIR`");
}

}  // namespace grancyl::client
