// Resumable downloads: what to do with a local copy of an artifact, given what the server
// reports now and the etag recorded when the local copy was started; and the small manifest
// (DIR/.grancyl-fetch) that records those etags.
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace grancyl::client {

enum class FetchAction { kSkip, kResume, kRestart };

struct FetchDecision {
  FetchAction action = FetchAction::kRestart;
  std::int64_t offset = 0;  // first byte to request
  bool check_etag = false;  // send if_match (resuming a copy whose etag is known)
};

// local_size < 0: no local file. recorded_etag empty: unknown (no manifest entry), in which
// case a local file is downloaded again whatever its size: it may be anyone's.
FetchDecision plan_fetch(std::int64_t local_size, const std::string& recorded_etag,
                         std::int64_t remote_size, const std::string& remote_etag);

// The local path for an artifact name, or nullopt if the name could escape `dir`
// (absolute, "..", empty or "." components, backslashes).
std::optional<std::filesystem::path> local_path_for(const std::filesystem::path& dir,
                                                    const std::string& name);

// The order to fetch a run's artifacts in: each XDMF sidecar (NAME.xmf) before the file it
// describes, so that, fetched from a running run whose files grow, the sidecar never lists
// frames the downloaded file lacks. Otherwise the server's order.
std::vector<std::string> fetch_order(std::vector<std::string> names);

class FetchManifest {
 public:
  explicit FetchManifest(std::filesystem::path dir);  // loads DIR/.grancyl-fetch if present
  std::string etag(const std::string& name) const;    // empty if not recorded
  void record(const std::string& name, const std::string& etag);  // and save
  static constexpr const char* kFileName = ".grancyl-fetch";

 private:
  void save() const;
  std::filesystem::path file_;
  std::map<std::string, std::string> etags_;
};

}  // namespace grancyl::client
