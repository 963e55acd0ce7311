#include "grancyl/io/errors.hpp"

#include "grancyl/io/salvage.hpp"

namespace grancyl::io {

namespace {
std::string describe(const std::filesystem::path& file, const std::string& object,
                     const std::string& problem) {
  std::string s = file.string();
  if (!object.empty()) s += " [" + object + "]";
  return s + ": " + problem;
}
}  // namespace

FileFormatError::FileFormatError(const std::filesystem::path& file, const std::string& object,
                                 const std::string& problem)
    : std::runtime_error(describe(file, object, problem)), file_(file), object_(object) {}

WriteError::WriteError(const std::filesystem::path& file, const std::string& problem)
    : std::runtime_error(describe(file, "", problem)), file_(file) {}

OutputMismatch::OutputMismatch(const std::filesystem::path& file, const std::string& key,
                               const std::string& stored, const std::string& expected)
    : std::runtime_error(describe(
          file, "",
          "written with " + key + " " + stored + ", but the scene now gives " + expected +
              "; one file holds one geometry, so the run cannot go on with this scene: set " + key +
              " back, or run it into a new directory (fill.from_file can start that "
              "from this run's newest checkpoint)")),
      file_(file),
      key_(key) {}

CheckpointMismatch::CheckpointMismatch(const std::filesystem::path& file, const std::string& key,
                                       const std::string& stored, const std::string& expected)
    : std::runtime_error(describe(file, "",
                                  "checkpoint does not match the scene: " + key + " is " + stored +
                                      " in the checkpoint but " + expected + " in the scene")),
      file_(file),
      key_(key),
      stored_(stored),
      expected_(expected) {}

bool environment_error(const std::string& error) {
  for (const char* env : {"disk full", "No space left", "Permission denied",
                          "Read-only file system", "Disk quota exceeded", "Input/output error",
                          "Too many open files", "File too large", "Stale file handle"})
    if (error.find(env) != std::string::npos) return true;
  return false;
}

std::filesystem::path damaged_name(const std::filesystem::path& file) {
  std::error_code ec;
  std::filesystem::path aside = file;
  aside += ".damaged";
  // Any entry takes the name, a dangling link too (exists() would follow it).
  for (int k = 2; std::filesystem::exists(std::filesystem::symlink_status(aside, ec)); ++k) {
    aside = file;
    aside += ".damaged." + std::to_string(k);
  }
  return aside;
}

std::string SalvageReport::describe(const std::string& unit) const {
  const std::string name = aside.filename().string();
  std::string text = "moved to " + name;
  if (kept == 0) {
    text += "; nothing in it could be read back (" +
            (stopped.empty() ? "no " + unit + "s" : stopped) + "), starting a new " + original;
    return text;
  }
  const auto count = [&](std::size_t k) {
    return std::to_string(k) + " " + unit + (k == 1 ? "" : "s");
  };
  if (kept == found)
    text += "; its " + count(kept) + " copied into a new " + original;
  else
    text += "; the first " + count(kept) + " of " + std::to_string(found) + " copied into a new " +
            original + " (" + stopped + ")";
  return text;
}

}  // namespace grancyl::io
