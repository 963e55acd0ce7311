// The `render` command line: pictures from an H5MD snapshot file, offline (no server). Used by
// the standalone grancyl-render and, through add_render_subcommand, by `grancyl-client render`.
// Options are described in docs/render.md and by --help.
#pragma once

#include <climits>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

namespace CLI {
class App;
}

namespace grancyl::render {

inline constexpr long kUnsetFrame = LONG_MIN;

// The command line as parsed; lengths are text so that "0.1L" (a fraction of the drum length)
// can be resolved once the file is open.
struct RenderArgs {
  std::filesystem::path file;  // H5MD snapshots
  std::filesystem::path out;   // a .png file (one frame) or a directory
  long frame = kUnsetFrame;    // one frame; negative counts from the end; default last
  std::size_t every = 0;       // > 0: a series of every k-th frame into `out`/
  std::size_t first = 0;
  long last = kUnsetFrame;       // series end (inclusive); negative counts from the end
  std::string view = "oblique";  // oblique | top | bottom | axial | slice
  std::string size = "1600x900";
  int supersample = 2;
  std::vector<double> from;  // oblique: direction towards the camera
  std::string slice_at = "0.5L", slice_width = "0.03L";
  double zoom = 1.0;
  double slope = 0;  // top/bottom: fixed surface slope instead of the fit
  bool have_slope = false;
  // Filters.
  std::string species;             // small | big
  std::string z_range;             // "lo:hi"; either side may be empty; values may end in L
  double trim_ends = 0;            // fraction of L removed at each end
  std::string ids;                 // "3,17,100-199"
  std::filesystem::path ids_file;  // ids separated by spaces, commas or newlines; # comments
  // A selection made in one frame and drawn in another (tracked bands).
  long select_frame = kUnsetFrame;
  std::string select_species, select_z;
  std::filesystem::path save_ids;  // write the selected ids here
  // Colours and legend.
  std::string colour = "species";  // species | speed | vz | z0
  std::string palette = "paper";   // paper (gold small, silver big) | red-blue (red big)
  std::string range;               // scalar range "min:max"
  std::string run_id;              // legend; default: the scene name in the file
  std::vector<std::string> notes;  // extra legend lines
  bool no_legend = false, no_outline = false;
  bool no_clock = false;  // no "REV STEP T" legend line (a frame whose clock is not its run's)
  int threads = 0;
  bool info = false;  // print the file's summary and frames, render nothing
  bool quiet = false;
};

// Declares the options on cmd (a subcommand or a whole program).
void define_render_options(CLI::App& cmd, RenderArgs& args);

// The checks that need no input file (--out given, --size, --from, option combinations), so
// that a caller can make them before it fetches the file. Throws std::invalid_argument naming
// the option. run_render makes them too.
void check_render_args(const RenderArgs& args);

// Runs a parsed command line; messages go to stderr prefixed by `program`. Returns 0, 2 for
// a usage error or an unreadable input file, 1 when an output cannot be written.
int run_render(const RenderArgs& args, const std::string& program = "grancyl-render");

// Adds `render` to a CLI11 program whose main() runs `action` after parsing (the pattern of
// grancyl-client's main): the subcommand's callback sets action to run_render.
CLI::App* add_render_subcommand(CLI::App& parent, std::function<int()>& action,
                                const std::string& program = "grancyl-client render");

// A whole program: parses argv and runs. grancyl-render's main() is this.
int render_main(int argc, char** argv);

}  // namespace grancyl::render
