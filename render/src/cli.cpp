// grancyl-render / `grancyl-client render`: option parsing and the command's work.
#include "grancyl/render/cli.hpp"

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <tuple>
#include <utility>

#include "grancyl/io/errors.hpp"
#include "grancyl/plot/png_file.hpp"
#include "grancyl/render/series.hpp"

namespace grancyl::render {
namespace {

// A usage problem found after parsing (bad value, option combination, frame out of range).
struct UsageError : std::invalid_argument {
  using std::invalid_argument::invalid_argument;
};

std::string trim(std::string s) {
  const auto a = s.find_first_not_of(" \t");
  if (a == std::string::npos) return {};
  const auto b = s.find_last_not_of(" \t");
  return s.substr(a, b - a + 1);
}

double parse_number(const std::string& text, const std::string& what) {
  try {
    std::size_t used = 0;
    const double v = std::stod(text, &used);
    if (used != text.size() || !std::isfinite(v)) throw std::invalid_argument(text);
    return v;
  } catch (const std::exception&) {
    throw UsageError(what + ": not a number: '" + text + "'");
  }
}

// "12.5" or "0.1L" (times the drum length).
double parse_length(std::string text, double L, const std::string& what) {
  text = trim(text);
  if (!text.empty() && (text.back() == 'L' || text.back() == 'l')) {
    text.pop_back();
    return parse_number(trim(text), what) * L;
  }
  return parse_number(text, what);
}

// "lo:hi" with either side optional.
void parse_range(const std::string& text, double L, std::optional<double>& lo,
                 std::optional<double>& hi, const std::string& what) {
  const auto colon = text.find(':');
  if (colon == std::string::npos) throw UsageError(what + ": expected lo:hi, got '" + text + "'");
  const std::string a = trim(text.substr(0, colon)), b = trim(text.substr(colon + 1));
  if (!a.empty()) lo = parse_length(a, L, what);
  if (!b.empty()) hi = parse_length(b, L, what);
  if (lo && hi && *lo > *hi) throw UsageError(what + ": lo > hi in '" + text + "'");
}

// "WxH", each side 16..16384.
std::pair<int, int> parse_size(const std::string& text) {
  int w = 0, h = 0;
  char x = 0, extra = 0;
  if (std::sscanf(text.c_str(), "%d%c%d%c", &w, &x, &h, &extra) != 3 || (x != 'x' && x != 'X') ||
      w < 16 || h < 16 || w > 16384 || h > 16384)
    throw UsageError("--size: expected WxH (16..16384), got '" + text + "'");
  return {w, h};
}

bool selecting(const RenderArgs& a) {
  return a.select_frame != kUnsetFrame || !a.select_species.empty() || !a.select_z.empty();
}

std::optional<int> parse_species(const std::string& s, const std::string& what) {
  if (s.empty()) return std::nullopt;
  if (s == "small" || s == "0") return 0;
  if (s == "big" || s == "1") return 1;
  throw UsageError(what + ": species is small or big, not '" + s + "'");
}

// Appends the ids of "3,17,100-199" to *out (or only checks them, out null); returns how many.
std::uint64_t add_ids(const std::string& text, std::vector<std::uint32_t>* out,
                      const std::string& what) {
  std::uint64_t count = 0;
  std::string token;
  auto id_of = [&](const std::string& t) -> std::uint32_t {
    const double v = parse_number(t, what);
    if (v < 0 || v > 4294967295.0 || v != std::floor(v))
      throw UsageError(what + ": not a particle id: '" + t + "'");
    return static_cast<std::uint32_t>(v);
  };
  std::string all;
  for (char c : text) all += (c == ',' || c == '\n' || c == '\t' || c == '\r') ? ' ' : c;
  std::stringstream words(all);
  while (words >> token) {
    const auto dash = token.find('-', 1);
    if (dash == std::string::npos) {
      const std::uint32_t id = id_of(token);
      if (out) out->push_back(id);
      ++count;
    } else {
      const std::uint32_t a = id_of(token.substr(0, dash)), b = id_of(token.substr(dash + 1));
      if (a > b || b - a > 100000000u) throw UsageError(what + ": bad id range '" + token + "'");
      if (out)
        for (std::uint64_t k = a; k <= b; ++k) out->push_back(static_cast<std::uint32_t>(k));
      count += std::uint64_t{b} - a + 1;
    }
  }
  return count;
}

std::string read_ids_file(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) throw UsageError(file.string() + ": cannot read the id list");
  std::string text, line;
  while (std::getline(in, line)) {
    const auto hash = line.find('#');
    if (hash != std::string::npos) line.resize(hash);
    text += line + "\n";
  }
  return text;
}

std::size_t frame_index(long k, std::size_t frames, const std::string& what) {
  const long n = static_cast<long>(frames);
  const long i = k < 0 ? n + k : k;
  if (i < 0 || i >= n)
    throw UsageError(what + " " + std::to_string(k) + " not in the file (" +
                     std::to_string(frames) + " frames)");
  return static_cast<std::size_t>(i);
}

// Option checks that read: CLI11 prints "--zoom: must be a number > 0, got 0", where its
// PositiveNumber said "Value 0 not in range 0.000000 to" and DBL_MAX in 309 digits (and let
// nan through). This one: a finite number in [lo, hi], open at lo when lo_open.
CLI::Validator number_in(double lo, bool lo_open, double hi, const std::string& what) {
  return CLI::Validator(
      [=](std::string& text) -> std::string {
        bool ok = false;
        try {
          std::size_t used = 0;
          const double v = std::stod(text, &used);
          ok = used == text.size() && std::isfinite(v) && (lo_open ? v > lo : v >= lo) && v <= hi;
        } catch (const std::exception&) {
        }
        return ok ? std::string() : "must be " + what + ", got " + text;
      },
      what);
}

CLI::Validator positive_number() {
  return number_in(0, true, std::numeric_limits<double>::max(), "a number > 0");
}

// A whole number in [lo, hi].
CLI::Validator integer_in(long long lo, long long hi, const std::string& what) {
  return CLI::Validator(
      [=](std::string& text) -> std::string {
        bool ok = false;
        try {
          std::size_t used = 0;
          const long long v = std::stoll(text, &used);
          ok = used == text.size() && v >= lo && v <= hi;
        } catch (const std::exception&) {
        }
        return ok ? std::string() : "must be " + what + ", got " + text;
      },
      what);
}

void print_info(const io::H5mdReader& reader, const std::filesystem::path& file) {
  const io::SnapshotInfo& i = reader.info();
  std::printf("file        %s\n", file.c_str());
  std::printf("run id      %s\n", run_id_of(reader, file).c_str());
  std::printf("creator     %s\n", i.creator.c_str());
  if (!i.author.empty()) std::printf("author      %s\n", i.author.c_str());
  std::printf("particles   %zu (%s)\n", i.particles, i.selection.c_str());
  std::printf("drum        D %g  L %g%s\n", i.drum_diameter, i.drum_length,
              i.periodic ? "  periodic" : "");
  std::printf("frames      %zu\n", i.frames);
  for (std::size_t k = 0; k < i.frames; ++k) {
    const io::SnapshotFrame f = reader.frame(k);
    std::printf("  %6zu  step %lld  time %.3f  rev %.2f\n", k, static_cast<long long>(f.step),
                f.time, f.revolutions);
  }
}

}  // namespace

void define_render_options(CLI::App& cmd, RenderArgs& a) {
  cmd.add_option("file", a.file, "H5MD snapshot file (grancyl run's snapshots)")->required();
  cmd.add_option("-o,--out", a.out,
                 "output: a .png file, or a directory (frame_NNNNNN.png; needed for --every)");
  cmd.add_option("--frame", a.frame,
                 "frame to draw (index; negative counts from the end; "
                 "default: the last)");
  cmd.add_option("--every", a.every, "draw every k-th frame as a numbered sequence")
      ->check(integer_in(1, std::numeric_limits<long long>::max(), "a whole number >= 1"));
  cmd.add_option("--first", a.first, "with --every: first frame index")->capture_default_str();
  cmd.add_option("--last", a.last,
                 "with --every: last frame index (inclusive; negative "
                 "counts from the end)");
  cmd.add_option("--view", a.view,
                 "oblique, top (normal to the fitted free surface), bottom, "
                 "axial (along the axis) or slice")
      ->check(CLI::IsMember({"oblique", "top", "bottom", "axial", "slice"}))
      ->capture_default_str();
  cmd.add_option("--size", a.size, "image size WxH in pixels")->capture_default_str();
  cmd.add_option("--supersample", a.supersample, "samples per pixel each way (1 = none)")
      ->check(integer_in(1, 4, "a whole number in [1, 4]"))
      ->capture_default_str();
  cmd.add_option("--from", a.from, "oblique: direction towards the camera, x,y,z")
      ->expected(3)
      ->delimiter(',');
  cmd.add_option("--slice-at", a.slice_at,
                 "slice: centre z (a number, or a fraction of L "
                 "such as 0.1L)")
      ->capture_default_str();
  cmd.add_option("--slice-width", a.slice_width, "slice: thickness (number or fraction of L)")
      ->capture_default_str();
  cmd.add_option("--zoom", a.zoom, "magnification about the image centre")
      ->check(positive_number())
      ->capture_default_str();
  cmd.add_option("--slope", a.slope, "top/bottom: surface slope dy/dx instead of the fit")
      ->each([&a](const std::string&) { a.have_slope = true; });
  cmd.add_option("--species", a.species, "draw only small or big particles")
      ->check(CLI::IsMember({"small", "big"}));
  cmd.add_option("--z", a.z_range,
                 "draw only z in lo:hi (numbers or fractions of L, e.g. "
                 "0.25L:0.5L; either side may be empty)");
  cmd.add_option("--trim-ends", a.trim_ends,
                 "remove end slices of this fraction of L "
                 "(the paper's 0.1)")
      ->check(number_in(0, false, 0.5, "a fraction in [0, 0.5]"))
      ->capture_default_str();
  cmd.add_option("--ids", a.ids, "draw only these particle ids: 3,17,100-199");
  cmd.add_option("--ids-file", a.ids_file, "draw only the ids listed in this file");
  cmd.add_option("--select-frame", a.select_frame,
                 "choose the particles in this frame (with --select-species / --select-z) and "
                 "draw those ids in the frame drawn");
  cmd.add_option("--select-species", a.select_species, "selection: small or big")
      ->check(CLI::IsMember({"small", "big"}));
  cmd.add_option("--select-z", a.select_z, "selection: z range lo:hi (numbers or fractions of L)");
  cmd.add_option("--save-ids", a.save_ids, "write the selected ids to this file");
  cmd.add_option("--colour,--color", a.colour,
                 "species, speed (|v|), vz (axial velocity) or z0 (axial position in frame 0, "
                 "or in --select-frame)")
      ->check(CLI::IsMember({"species", "speed", "vz", "z0"}))
      ->capture_default_str();
  cmd.add_option("--palette", a.palette,
                 "species colours: paper (gold small, silver big) or "
                 "red-blue (red big, blue small, as in the plots)")
      ->check(CLI::IsMember({"paper", "red-blue"}))
      ->capture_default_str();
  cmd.add_option("--range", a.range,
                 "scalar colour range min:max (default: the drawn grains' 1st to 99th percentile; "
                 "z0: 0 to L)");
  cmd.add_option("--run-id", a.run_id, "run id in the legend (default: the scene's name)");
  cmd.add_option("--note", a.notes, "an extra legend line (repeatable)");
  cmd.add_flag("--no-legend", a.no_legend, "no legend text");
  cmd.add_flag("--no-clock", a.no_clock,
               "no REV/STEP/T legend line, for a frame whose clock is not its run's (a restart "
               "from a checkpoint starts at 0): say the time with --run-id or --note");
  cmd.add_flag("--no-outline", a.no_outline, "no cylinder outline");
  cmd.add_option("--threads", a.threads, "threads (0: all the OpenMP default allows)")
      ->check(integer_in(0, std::numeric_limits<int>::max(), "a whole number >= 0"))
      ->capture_default_str();
  cmd.add_flag("--info", a.info, "print the file's summary and frame list; draw nothing");
  cmd.add_flag("-q,--quiet", a.quiet, "do not print the files written");
}

void check_render_args(const RenderArgs& a) {
  if (a.info) return;
  if (a.out.empty()) throw UsageError("--out is required");
  parse_size(a.size);
  if (!a.from.empty() &&
      (a.from.size() != 3 || (a.from[0] == 0 && a.from[1] == 0 && a.from[2] == 0)))
    throw UsageError("--from: expected a non-zero direction x,y,z");
  // Syntax of everything that needs no file; lengths against L = 1 (only the drum's own length
  // is known later, and "0.1L" parses the same whatever L is).
  std::uint64_t ids = 0;
  if (!a.ids.empty()) ids += add_ids(a.ids, nullptr, "--ids");
  if (!a.ids_file.empty()) ids += add_ids(read_ids_file(a.ids_file), nullptr, "--ids-file");
  auto check_range = [](const std::string& text, const std::string& what) {
    std::optional<double> lo, hi;
    if (!text.empty()) parse_range(text, 1.0, lo, hi, what);
  };
  check_range(a.z_range, "--z");
  check_range(a.select_z, "--select-z");
  check_range(a.range, "--range");
  parse_length(a.slice_at, 1.0, "--slice-at");
  if (!(parse_length(a.slice_width, 1.0, "--slice-width") > 0))
    throw UsageError("--slice-width must be positive");
  parse_species(a.species, "--species");
  parse_species(a.select_species, "--select-species");
  if (selecting(a) && ids > 0) throw UsageError("use either --ids/--ids-file or --select-*");
  if (!selecting(a) && !a.save_ids.empty())
    throw UsageError("--save-ids needs a selection (--select-*)");
  if (a.every > 0 && a.frame != kUnsetFrame) throw UsageError("use either --frame or --every");
  if (a.every > 0 && a.out.extension() == ".png")
    throw UsageError("--every writes a sequence: --out must be a directory");
}

int run_render(const RenderArgs& a, const std::string& program) {
  try {
    const io::H5mdReader reader(a.file);
    const io::SnapshotInfo& fi = reader.info();
    if (a.info) {
      print_info(reader, a.file);
      return 0;
    }
    check_render_args(a);
    if (fi.frames == 0) throw UsageError(a.file.string() + ": no frames");
    const DrumGeometry drum = drum_of(fi);
    const double L = drum.length;

    RenderOptions o;
    o.view = *parse_view(a.view);
    std::tie(o.width, o.height) = parse_size(a.size);
    o.supersample = a.supersample;
    if (!a.from.empty()) o.oblique_from = {a.from[0], a.from[1], a.from[2]};
    o.slice_z = parse_length(a.slice_at, L, "--slice-at");
    o.slice_thickness = parse_length(a.slice_width, L, "--slice-width");
    if (!(o.slice_thickness > 0)) throw UsageError("--slice-width must be positive");
    o.zoom = a.zoom;
    if (a.have_slope) o.surface_slope = a.slope;
    o.filters.species = parse_species(a.species, "--species");
    if (!a.z_range.empty()) parse_range(a.z_range, L, o.filters.z_min, o.filters.z_max, "--z");
    o.filters.end_trim = a.trim_ends;
    if (!a.ids.empty()) add_ids(a.ids, &o.filters.ids, "--ids");
    if (!a.ids_file.empty()) add_ids(read_ids_file(a.ids_file), &o.filters.ids, "--ids-file");
    o.species_colour = palette_colours(*parse_palette(a.palette));
    if (!a.range.empty()) parse_range(a.range, 1.0, o.scalar_min, o.scalar_max, "--range");
    o.outline = !a.no_outline;
    o.legend = !a.no_legend;
    o.legend_lines = a.notes;
    // Which colour is which species, in the picture itself.
    if (a.colour == "species")
      o.legend_lines.insert(o.legend_lines.begin(), a.palette == "red-blue"
                                                        ? "RED BIG  BLUE SMALL"
                                                        : "SILVER BIG  GOLD SMALL");
    o.threads = a.threads;

    FrameStyle style;
    style.run_id = a.run_id.empty() ? run_id_of(reader, a.file) : a.run_id;
    style.show_time = !a.no_clock;
    if (a.colour != "species") style.scalar = *parse_scalar_field(a.colour);

    if (selecting(a)) {
      const std::size_t k = frame_index(a.select_frame == kUnsetFrame ? 0 : a.select_frame,
                                        fi.frames, "--select-frame");
      Filters sel;
      sel.species = parse_species(a.select_species, "--select-species");
      if (!a.select_z.empty()) parse_range(a.select_z, L, sel.z_min, sel.z_max, "--select-z");
      o.filters.ids = select_ids(reader.frame(k), drum, sel);
      if (o.filters.ids.empty()) throw UsageError("the selection holds no particles");
      style.reference_frame = k;
      if (!a.quiet) std::printf("selected %zu particles in frame %zu\n", o.filters.ids.size(), k);
      if (!a.save_ids.empty()) {
        std::ofstream out(a.save_ids);
        out << "# " << o.filters.ids.size() << " ids selected in frame " << k << " of "
            << a.file.string() << "\n";
        for (std::uint32_t id : o.filters.ids) out << id << "\n";
        if (!out) throw std::runtime_error(a.save_ids.string() + ": cannot write");
      }
    }

    if (a.every > 0) {
      SeriesOptions s;
      s.first = a.first;
      if (a.last != kUnsetFrame) s.last = frame_index(a.last, fi.frames, "--last");
      if (s.first >= fi.frames)
        throw UsageError("--first " + std::to_string(s.first) + " not in the file (" +
                         std::to_string(fi.frames) + " frames)");
      s.style = style;
      if (!a.quiet)
        s.on_written = [](std::size_t, std::size_t frame, const std::filesystem::path& f) {
          std::printf("%s (frame %zu)\n", f.c_str(), frame);
        };
      const int n = render_file_series(a.file, a.out, a.every, o, s);
      if (!a.quiet) std::printf("%d images\n", n);
      return 0;
    }

    const std::size_t k = frame_index(a.frame == kUnsetFrame ? -1 : a.frame, fi.frames, "--frame");
    std::filesystem::path file = a.out;
    const std::filesystem::path dir = file.extension() == ".png" ? file.parent_path() : a.out;
    if (!dir.empty()) {
      std::error_code ec;
      std::filesystem::create_directories(dir, ec);
      if (ec) throw std::runtime_error(dir.string() + ": cannot create (" + ec.message() + ")");
    }
    if (file.extension() != ".png") {
      char name[32];
      std::snprintf(name, sizeof name, "frame_%06zu.png", k);
      file = a.out / name;
    }
    const plot::Canvas img = render_frame(reader, k, o, style);
    plot::write_png(file, img);
    if (!a.quiet) std::printf("%s\n", file.c_str());
    return 0;
  } catch (const io::FileFormatError& e) {
    std::fprintf(stderr, "%s: %s\n", program.c_str(), e.what());
    return 2;
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "%s: %s\n", program.c_str(), e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: %s\n", program.c_str(), e.what());
    return 1;
  }
}

CLI::App* add_render_subcommand(CLI::App& parent, std::function<int()>& action,
                                const std::string& program) {
  auto args = std::make_shared<RenderArgs>();
  CLI::App* cmd = parent.add_subcommand(
      "render",
      "draw particle pictures (PNG) from an H5MD snapshot file: oblique, top, "
      "axial and slice views, filters, tracked selections, frame sequences");
  define_render_options(*cmd, *args);
  cmd->callback([&action, args, program] {
    action = [args, program] { return run_render(*args, program); };
  });
  return cmd;
}

int render_main(int argc, char** argv) {
  RenderArgs args;
  CLI::App app{"Draw pictures of the drum from an H5MD snapshot file (docs/render.md).",
               "grancyl-render"};
  define_render_options(app, args);
  app.footer("Exit status: 0 ok, 2 usage error or unreadable input, 1 output not written.");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? 0 : 2;
  }
  return run_render(args, "grancyl-render");
}

}  // namespace grancyl::render
