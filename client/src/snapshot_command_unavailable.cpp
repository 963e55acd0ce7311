// snapshot in a build without the H5MD writer (grancyl_io).
#include "commands.hpp"
#include "exit_codes.hpp"
#include "snapshot_request.hpp"

namespace grancyl::client {

int snapshot_command(Connection&, const SnapshotArgs& a) {
  snapshot_request(a);  // usage errors first, as in a full build
  throw ClientError(ExitCode::kUsage,
                    "this grancyl-client was built without HDF5 support, so it cannot write "
                    "snapshots; fetch the run's snapshot files with `grancyl-client fetch " +
                        a.run_id + " --out DIR`");
}

}  // namespace grancyl::client
