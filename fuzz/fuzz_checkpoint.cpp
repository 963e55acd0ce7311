// The checkpoint readers on arbitrary files: FileFormatError or CheckpointMismatch (or a
// SceneError for the stored scene text), never a crash, another exception or a hang.
#include <hdf5.h>

#include "fuzz_util.hpp"
#include "grancyl/io/checkpoint.hpp"
#include "grancyl/scene_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const bool quiet = [] { return H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr) >= 0; }();
  (void)quiet;
  const auto& file = grancyl::fuzz::input_file(data, size, ".h5");
  namespace io = grancyl::io;
  try {
    const io::CheckpointInfo info = io::read_checkpoint_info(file);
    (void)info;
  } catch (const io::FileFormatError&) {
  } catch (const io::CheckpointMismatch&) {
  }
  try {
    const grancyl::SimulationState st = io::read_checkpoint_unchecked(file);
    (void)st;
  } catch (const io::FileFormatError&) {
  } catch (const io::CheckpointMismatch&) {
  }
  try {
    const grancyl::Scene scene = io::read_checkpoint_scene(file);
    (void)scene;
  } catch (const io::FileFormatError&) {
  } catch (const io::CheckpointMismatch&) {
  } catch (const grancyl::SceneError&) {
  }
  return 0;
}
