// fetch ID --out DIR: download a run's artifacts in chunks; a rerun skips complete files and
// appends to partial ones.
#include <fnmatch.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>

#include "commands.hpp"
#include "exit_codes.hpp"
#include "fetch_plan.hpp"
#include "json_text.hpp"
#include "run_format.hpp"

namespace grancyl::client {

namespace v1 = grancyl::v1;
namespace fs = std::filesystem;

namespace {

bool selected(const std::string& name, const std::vector<std::string>& patterns) {
  if (patterns.empty()) return true;
  for (const auto& p : patterns)
    if (p == name || fnmatch(p.c_str(), name.c_str(), 0) == 0) return true;
  return false;
}

std::string bytes_text(std::int64_t n) {
  return format_si(static_cast<double>(n)) + "B";
}

// On a terminal, a byte counter on stderr while a large file comes in, redrawn at most every
// half second and wiped when the file is done (its line on stdout says the rest).
class ByteCounter {
 public:
  ByteCounter(const std::string& name, std::int64_t total, bool json)
      : name_(name), total_(total), on_(!json && isatty(STDERR_FILENO)) {}
  ~ByteCounter() {
    if (drawn_) std::fprintf(stderr, "\r\033[K");
  }
  void update(std::int64_t have) {
    if (!on_) return;
    const auto now = std::chrono::steady_clock::now();
    if (drawn_ && now - last_ < std::chrono::milliseconds(500)) return;
    last_ = now;
    drawn_ = true;
    const double pct = total_ > 0 ? 100.0 * static_cast<double>(have) / total_ : 100.0;
    std::fprintf(stderr, "\r\033[K%s  %s of %s  %.0f%%", name_.c_str(), bytes_text(have).c_str(),
                 bytes_text(total_).c_str(), pct);
    std::fflush(stderr);
  }

 private:
  std::string name_;
  std::int64_t total_;
  bool on_, drawn_ = false;
  std::chrono::steady_clock::time_point last_{};
};

struct Transfer {
  std::int64_t received = 0;
  // FAILED_PRECONDITION on if_match (changed since the partial copy), or ABORTED (changed
  // while it was sent): start over from byte 0.
  bool etag_changed = false;
  std::string etag;  // of the file as sent
};

// Streams [offset, end) of the artifact into `file` (already positioned at offset).
Transfer stream_into(Connection& c, const std::string& run_id, const v1::Artifact& a,
                     const FetchDecision& d, int chunk_kib, std::ofstream& file,
                     const fs::path& local) {
  v1::FetchArtifactRequest req;
  req.set_run_id(run_id);
  req.set_name(a.name());
  req.set_offset(d.offset);
  req.set_chunk_size(chunk_kib * 1024);
  if (d.check_etag) req.set_if_match(a.etag());
  auto ctx = c.stream_context();
  auto reader = c.stub().FetchArtifact(ctx.get(), req);
  Transfer t;
  ByteCounter counter(a.name(), a.size_bytes(), c.options().json);
  std::int64_t expected = d.offset;
  v1::ArtifactChunk chunk;
  while (reader->Read(&chunk)) {
    if (chunk.offset() != expected) {
      ctx->TryCancel();
      reader->Finish();
      throw ClientError(ExitCode::kServer, "fetch " + a.name() + ": chunk at byte " +
                                               std::to_string(chunk.offset()) + ", expected " +
                                               std::to_string(expected) + "; fetch again");
    }
    file.write(chunk.data().data(), static_cast<std::streamsize>(chunk.data().size()));
    file.flush();  // what is on disk is always a prefix of the file: safe to resume
    if (!file)
      throw ClientError(ExitCode::kUsage,
                        "cannot write " + local.string() + ": check free space and permissions");
    if (!chunk.etag().empty()) t.etag = chunk.etag();
    expected += static_cast<std::int64_t>(chunk.data().size());
    t.received += static_cast<std::int64_t>(chunk.data().size());
    counter.update(expected);
  }
  const grpc::Status status = reader->Finish();
  if ((status.error_code() == grpc::StatusCode::FAILED_PRECONDITION && d.check_etag) ||
      status.error_code() == grpc::StatusCode::ABORTED) {
    t.etag_changed = true;
    return t;
  }
  c.check(status, "fetch " + a.name() + " of run " + run_id);
  return t;
}

void report(bool json, const std::string& name, const char* action, std::int64_t size,
            std::int64_t received, std::int64_t resumed_at) {
  if (json) {
    std::printf("{\"name\":%s,\"action\":\"%s\",\"size_bytes\":%lld,\"received_bytes\":%lld}\n",
                json_string(name).c_str(), action, static_cast<long long>(size),
                static_cast<long long>(received));
  } else if (resumed_at > 0) {
    std::printf("%-40s %9s  resumed at %s\n", name.c_str(), bytes_text(size).c_str(),
                bytes_text(resumed_at).c_str());
  } else {
    std::printf("%-40s %9s  %s\n", name.c_str(), bytes_text(size).c_str(), action);
  }
  std::fflush(stdout);
}

}  // namespace

int fetch_command(Connection& c, const FetchArgs& a) {
  v1::ListArtifactsRequest req;
  req.set_run_id(a.run_id);
  v1::ListArtifactsResponse list;
  {
    auto ctx = c.call_context();
    c.check(c.stub().ListArtifacts(ctx.get(), req, &list), "list artifacts of run " + a.run_id);
  }
  const fs::path dir = a.out_dir;
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec)
    throw ClientError(ExitCode::kUsage, "cannot create " + dir.string() + ": " + ec.message());
  FetchManifest manifest(dir);
  const bool json = c.options().json;
  int matched = 0;

  std::vector<std::string> names;
  std::map<std::string, const v1::Artifact*> by_name;
  for (const auto& art : list.artifacts()) {
    names.push_back(art.name());
    by_name[art.name()] = &art;
  }
  for (const std::string& name : fetch_order(names)) {
    const v1::Artifact& art = *by_name.at(name);
    if (!selected(art.name(), a.names)) continue;
    ++matched;
    const auto local = local_path_for(dir, art.name());
    if (!local) {
      std::fprintf(stderr, "skipping artifact with unsafe name '%s'\n", art.name().c_str());
      continue;
    }
    fs::create_directories(local->parent_path(), ec);
    const std::int64_t local_size =
        fs::exists(*local) ? static_cast<std::int64_t>(fs::file_size(*local)) : -1;
    FetchDecision d =
        plan_fetch(local_size, manifest.etag(art.name()), art.size_bytes(), art.etag());
    if (d.action == FetchAction::kSkip) {
      manifest.record(art.name(), art.etag());
      report(json, art.name(), "up to date", art.size_bytes(), 0, 0);
      continue;
    }
    constexpr int kAttempts = 3;
    for (int attempt = 0;; ++attempt) {
      if (attempt == kAttempts)
        throw ClientError(ExitCode::kServer,
                          "fetch " + art.name() + ": the file changed during each of " +
                              std::to_string(kAttempts) +
                              " downloads (a running run writes its time series and snapshots "
                              "at every sample); pause the run, or fetch it when it finishes");
      manifest.record(art.name(), art.etag());
      std::ofstream file(*local, d.action == FetchAction::kResume
                                     ? std::ios::binary | std::ios::app
                                     : std::ios::binary | std::ios::trunc);
      if (!file)
        throw ClientError(ExitCode::kUsage, "cannot write " + local->string() +
                                                ": check the --out directory's permissions");
      const Transfer t = stream_into(c, a.run_id, art, d, a.chunk_kib, file, *local);
      if (t.etag_changed) {  // the file changed since the partial copy: start over
        d = {FetchAction::kRestart, 0, false};
        continue;
      }
      if (!t.etag.empty()) manifest.record(art.name(), t.etag);
      report(json, art.name(), d.action == FetchAction::kResume ? "resumed" : "fetched",
             d.offset + t.received, t.received, d.action == FetchAction::kResume ? d.offset : 0);
      break;
    }
  }
  if (matched == 0 && !a.names.empty())
    throw ClientError(ExitCode::kUsage, "no artifact of run " + a.run_id +
                                            " matches; see them with `grancyl-client fetch " +
                                            a.run_id + " --out DIR` (no --name)");
  return 0;
}

}  // namespace grancyl::client
