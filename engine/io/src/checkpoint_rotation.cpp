#include <algorithm>
#include <charconv>
#include <cstdio>
#include <utility>

#include "grancyl/io/checkpoint.hpp"

namespace grancyl::io {

namespace {

constexpr std::string_view kPrefix = "ckpt-";
constexpr std::string_view kSuffix = ".h5";

// Step number of a rotation file name ("ckpt-000000001200.h5" -> 1200), or -1.
std::int64_t step_of(const std::string& name) {
  if (name.size() < kPrefix.size() + 12 + kSuffix.size() || !name.starts_with(kPrefix) ||
      !name.ends_with(kSuffix)) {
    return -1;
  }
  const char* first = name.data() + kPrefix.size();
  const char* last = name.data() + name.size() - kSuffix.size();
  if (!std::all_of(first, last, [](char c) { return c >= '0' && c <= '9'; })) return -1;
  std::int64_t step = -1;
  const auto r = std::from_chars(first, last, step);
  return r.ec == std::errc() && r.ptr == last ? step : -1;
}

std::vector<std::pair<std::int64_t, std::filesystem::path>> scan(const std::filesystem::path& dir) {
  std::vector<std::pair<std::int64_t, std::filesystem::path>> out;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(dir, ec)) {
    const std::int64_t step = step_of(e.path().filename().string());
    if (step >= 0 && e.is_regular_file(ec)) out.emplace_back(step, e.path());
  }
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace

CheckpointRotation::CheckpointRotation(std::filesystem::path dir, int keep)
    : dir_(std::move(dir)), keep_(std::max(keep, 1)) {}

std::filesystem::path CheckpointRotation::path_for(std::int64_t step) const {
  char name[48];
  std::snprintf(name, sizeof name, "ckpt-%012lld.h5", static_cast<long long>(step));
  return dir_ / name;
}

std::filesystem::path CheckpointRotation::write(const SimulationState& state, const Scene& scene,
                                                std::string_view scene_toml,
                                                std::optional<std::int64_t> samples_taken) const {
  std::error_code ec;
  std::filesystem::create_directories(dir_, ec);
  if (ec) throw WriteError(dir_, "cannot create directory: " + ec.message());
  const auto file = path_for(state.step);
  write_checkpoint(file, state, scene, scene_toml, samples_taken);
  prune();
  return file;
}

std::vector<std::filesystem::path> CheckpointRotation::list() const {
  std::vector<std::filesystem::path> out;
  for (auto& [step, p] : scan(dir_)) out.push_back(std::move(p));
  return out;
}

std::optional<CheckpointRotation::Found> CheckpointRotation::newest_readable(
    const Scene& expected) const {
  Found found;
  const auto files = list();
  for (auto it = files.rbegin(); it != files.rend(); ++it) {
    try {
      found.state = read_checkpoint(*it, expected);
      found.file = *it;
      return found;
    } catch (const FileFormatError& e) {
      found.skipped.emplace_back(e.what());
      found.skipped_files.push_back(*it);
    }
  }
  return std::nullopt;
}

void CheckpointRotation::ignore(const std::filesystem::path& file) {
  ignored_.push_back(file);
}

void CheckpointRotation::prune() const {
  std::error_code ec;
  auto files = scan(dir_);
  std::erase_if(files, [&](const auto& f) {
    return std::find(ignored_.begin(), ignored_.end(), f.second) != ignored_.end();
  });
  const auto keep = static_cast<std::size_t>(keep_);
  for (std::size_t k = 0; k + keep < files.size(); ++k)
    std::filesystem::remove(files[k].second, ec);
  // Leftovers of a write that died before its rename.
  for (const auto& e : std::filesystem::directory_iterator(dir_, ec)) {
    const std::string name = e.path().filename().string();
    if (name.ends_with(".h5.tmp") && step_of(name.substr(0, name.size() - 4)) >= 0) {
      std::filesystem::remove(e.path(), ec);
    }
  }
}

}  // namespace grancyl::io
