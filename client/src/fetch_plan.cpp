#include "fetch_plan.hpp"

#include <algorithm>
#include <fstream>
#include <system_error>

namespace grancyl::client {

FetchDecision plan_fetch(std::int64_t local_size, const std::string& recorded_etag,
                         std::int64_t remote_size, const std::string& remote_etag) {
  if (local_size < 0 || local_size > remote_size) return {FetchAction::kRestart, 0, false};
  // No etag recorded: the local file did not come from `fetch` (the manifest is written before
  // each download begins), so neither its size nor its bytes say anything.
  if (recorded_etag.empty() || recorded_etag != remote_etag)
    return {FetchAction::kRestart, 0, false};
  if (local_size == remote_size) return {FetchAction::kSkip, local_size, false};
  if (local_size == 0) return {FetchAction::kRestart, 0, false};
  return {FetchAction::kResume, local_size, true};
}

std::vector<std::string> fetch_order(std::vector<std::string> names) {
  std::stable_partition(names.begin(), names.end(),
                        [](const std::string& n) { return n.ends_with(".xmf"); });
  return names;
}

std::optional<std::filesystem::path> local_path_for(const std::filesystem::path& dir,
                                                    const std::string& name) {
  if (name.empty() || name.front() == '/' || name.find('\\') != std::string::npos ||
      name.find('\0') != std::string::npos)
    return std::nullopt;
  std::filesystem::path rel;
  std::size_t start = 0;
  while (start <= name.size()) {
    const std::size_t end = std::min(name.find('/', start), name.size());
    const std::string part = name.substr(start, end - start);
    if (part.empty() || part == "." || part == "..") return std::nullopt;
    rel /= part;
    start = end + 1;
  }
  if (rel.filename() == FetchManifest::kFileName) return std::nullopt;
  return dir / rel;
}

FetchManifest::FetchManifest(std::filesystem::path dir) : file_(dir / kFileName) {
  std::ifstream in(file_);
  std::string line;
  while (std::getline(in, line)) {
    const auto tab = line.find('\t');
    if (tab != std::string::npos) etags_[line.substr(tab + 1)] = line.substr(0, tab);
  }
}

std::string FetchManifest::etag(const std::string& name) const {
  const auto it = etags_.find(name);
  return it == etags_.end() ? std::string() : it->second;
}

void FetchManifest::record(const std::string& name, const std::string& etag) {
  if (etags_[name] == etag) return;
  etags_[name] = etag;
  save();
}

void FetchManifest::save() const {
  // Written whole to a temporary file and renamed, so a crash leaves the old or the new one.
  const auto tmp = std::filesystem::path(file_.string() + ".tmp");
  {
    std::ofstream out(tmp, std::ios::trunc);
    for (const auto& [name, etag] : etags_) out << etag << '\t' << name << '\n';
  }
  std::error_code ec;
  std::filesystem::rename(tmp, file_, ec);
}

}  // namespace grancyl::client
