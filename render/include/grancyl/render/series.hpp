// Rendering H5MD snapshot files (engine/include/grancyl/io/h5md.hpp): one frame, a numbered
// PNG sequence for animations, and particle selections resolved in one frame and followed
// into others (the paper's before/after views of tracked bands).
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "grancyl/io/h5md.hpp"
#include "grancyl/particles.hpp"
#include "grancyl/render/renderer.hpp"

namespace grancyl::render {

// Spans over a frame's or an engine state's arrays (which must outlive the view); scalar is
// left empty.
ParticleView view_of(const io::SnapshotFrame& frame);
ParticleView view_of(const Particles& particles);
// |v| or |omega| per particle of an engine state, for ParticleView::scalar (snapshot files
// hold no angular velocities, so spin pictures come from a live state or a checkpoint).
std::vector<double> speed_of(const Particles& particles);
std::vector<double> spin_of(const Particles& particles);
DrumGeometry drum_of(const io::SnapshotInfo& info);

// Per-particle values computed from a frame for ColourMode::kScalar.
enum class ScalarField {
  kNone,
  kSpeed,          // |v|; needs velocities in the file
  kAxialVelocity,  // v_z
  kStartZ,         // z of the same particle id in the reference frame (tracks migration)
};
std::optional<ScalarField> parse_scalar_field(std::string_view name);  // "speed", "vz", "z0"
std::string_view scalar_field_label(ScalarField f);                    // "SPEED", "VZ", "Z0"

struct FrameStyle {
  std::string run_id;                       // legend "RUN <id>"; empty: no run line
  bool show_time = true;                    // legend "REV <r>  STEP <s>  T <t>"
  ScalarField scalar = ScalarField::kNone;  // with colour kScalar
  std::size_t reference_frame = 0;          // kStartZ
};

// The run id a file names: /parameters' scene name when present, else the file's stem.
std::string run_id_of(const io::H5mdReader& reader, const std::filesystem::path& file);

// Renders frame `index` of an open file: drum from the file, legend lines from the style,
// scalars computed as asked (options.colour is set to kScalar when style.scalar is not kNone).
// Throws io::FileFormatError, std::invalid_argument (kSpeed without velocities, bad index).
plot::Canvas render_frame(const io::H5mdReader& reader, std::size_t index, RenderOptions options,
                          const FrameStyle& style = {}, RenderInfo* info = nullptr);

// Ids of the particles of a frame that pass the filters, ascending: a set to follow into
// later frames through Filters::ids.
std::vector<std::uint32_t> select_ids(const io::SnapshotFrame& frame, const DrumGeometry& drum,
                                      const Filters& filters);

struct SeriesOptions {
  std::size_t first = 0;            // first frame index
  std::optional<std::size_t> last;  // last frame index (inclusive); default: the end
  std::string prefix = "frame_";    // files prefix000000.png, prefix000001.png, ...
  FrameStyle style;
  // Called after each image is written (sequence number, frame index, file); for progress.
  std::function<void(std::size_t, std::size_t, const std::filesystem::path&)> on_written;
};

// Renders every every_k-th frame from `first` into out_dir (created if missing) as a
// sequence numbered from 0 with six digits (frame_000000.png, frame_000001.png, ...: what
// `ffmpeg -i frame_%06d.png` wants). Returns the number of images written. Throws
// io::FileFormatError (input), std::runtime_error (output), std::invalid_argument.
int render_file_series(const std::filesystem::path& h5md, const std::filesystem::path& out_dir,
                       std::size_t every_k, const RenderOptions& options,
                       const SeriesOptions& series = {});

}  // namespace grancyl::render
