#include "run_registry.hpp"

#include <sqlite3.h>

#include <chrono>
#include <cstring>
#include <stdexcept>

#include "errors.hpp"

namespace grancyl::server {
namespace {

[[noreturn]] void fail(sqlite3* db, const std::string& what) {
  throw ServiceError(ErrorCode::kInternal,
                     "registry: " + what + ": " + (db ? sqlite3_errmsg(db) : "no database"));
}

// One prepared statement; finalized on scope exit.
class Stmt {
 public:
  Stmt(sqlite3* db, const char* sql) : db_(db) {
    if (sqlite3_prepare_v2(db, sql, -1, &st_, nullptr) != SQLITE_OK) fail(db, "prepare");
  }
  ~Stmt() { sqlite3_finalize(st_); }
  Stmt(const Stmt&) = delete;
  Stmt& operator=(const Stmt&) = delete;

  Stmt& bind(int i, std::int64_t v) {
    check(sqlite3_bind_int64(st_, i, v));
    return *this;
  }
  Stmt& bind(int i, int v) {
    check(sqlite3_bind_int64(st_, i, v));
    return *this;
  }
  Stmt& bind(int i, double v) {
    check(sqlite3_bind_double(st_, i, v));
    return *this;
  }
  Stmt& bind(int i, const std::string& v) {
    check(sqlite3_bind_text(st_, i, v.data(), static_cast<int>(v.size()), SQLITE_TRANSIENT));
    return *this;
  }
  Stmt& bind_blob(int i, const std::vector<double>& v) {
    check(sqlite3_bind_blob(st_, i, v.data(), static_cast<int>(v.size() * sizeof(double)),
                            SQLITE_TRANSIENT));
    return *this;
  }
  // True while a row is available.
  bool step() {
    const int rc = sqlite3_step(st_);
    if (rc == SQLITE_ROW) return true;
    if (rc == SQLITE_DONE) return false;
    fail(db_, "step");
  }
  std::int64_t i64(int c) const { return sqlite3_column_int64(st_, c); }
  double f64(int c) const { return sqlite3_column_double(st_, c); }
  std::string text(int c) const {
    const auto* p = sqlite3_column_text(st_, c);
    return p ? std::string(reinterpret_cast<const char*>(p),
                           static_cast<std::size_t>(sqlite3_column_bytes(st_, c)))
             : std::string();
  }
  std::vector<double> doubles(int c) const {
    const void* p = sqlite3_column_blob(st_, c);
    const auto n = static_cast<std::size_t>(sqlite3_column_bytes(st_, c)) / sizeof(double);
    std::vector<double> v(n);
    if (n > 0) std::memcpy(v.data(), p, n * sizeof(double));
    return v;
  }

 private:
  void check(int rc) {
    if (rc != SQLITE_OK) fail(db_, "bind");
  }
  sqlite3* db_;
  sqlite3_stmt* st_ = nullptr;
};

constexpr const char* kRunColumns =
    "run_id, name, state, scene_toml, created_ms, started_ms, finished_ms, step, "
    "revolutions_done, revolutions_planned, particle_count, omega, threads, last_error, "
    "final_digest, latest_checkpoint, queue_order";

RunRecord read_run(const Stmt& s) {
  RunRecord r;
  r.run_id = s.text(0);
  r.name = s.text(1);
  r.state = run_state_from_int(static_cast<int>(s.i64(2))).value_or(RunState::kFailed);
  r.scene_toml = s.text(3);
  r.created_ms = s.i64(4);
  r.started_ms = s.i64(5);
  r.finished_ms = s.i64(6);
  r.step = s.i64(7);
  r.revolutions_done = s.f64(8);
  r.revolutions_planned = s.f64(9);
  r.particle_count = s.i64(10);
  r.omega = s.f64(11);
  r.threads = static_cast<int>(s.i64(12));
  r.last_error = s.text(13);
  r.final_digest = s.text(14);
  r.latest_checkpoint = s.text(15);
  r.queue_order = s.i64(16);
  return r;
}

void bind_run(Stmt& s, const RunRecord& r) {
  s.bind(1, r.run_id).bind(2, r.name).bind(3, static_cast<int>(r.state)).bind(4, r.scene_toml);
  s.bind(5, r.created_ms).bind(6, r.started_ms).bind(7, r.finished_ms).bind(8, r.step);
  s.bind(9, r.revolutions_done).bind(10, r.revolutions_planned).bind(11, r.particle_count);
  s.bind(12, r.omega).bind(13, r.threads).bind(14, r.last_error).bind(15, r.final_digest);
  s.bind(16, r.latest_checkpoint).bind(17, r.queue_order);
}

}  // namespace

std::int64_t now_ms() {
  using namespace std::chrono;
  return duration_cast<milliseconds>(system_clock::now().time_since_epoch()).count();
}

EventType event_type_of(EventKind k) {
  switch (k) {
    case EventKind::kStarted:
      return EventType::kStarted;
    case EventKind::kResumed:
      return EventType::kResumed;
    case EventKind::kPaused:
      return EventType::kPaused;
    case EventKind::kCheckpoint:
      return EventType::kCheckpoint;
    case EventKind::kSnapshot:
      return EventType::kSnapshot;
    case EventKind::kMilestone:
      return EventType::kMilestone;
    case EventKind::kWarning:
      return EventType::kWarning;
    case EventKind::kError:
      return EventType::kError;
    case EventKind::kFinished:
      return EventType::kFinished;
    case EventKind::kCancelled:
      return EventType::kCancelled;
  }
  return EventType::kMilestone;
}

RunRegistry::RunRegistry(const std::filesystem::path& db_file) {
  if (sqlite3_open_v2(db_file.c_str(), &db_,
                      SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_FULLMUTEX,
                      nullptr) != SQLITE_OK) {
    std::string msg = db_ ? sqlite3_errmsg(db_) : "out of memory";
    sqlite3_close(db_);
    db_ = nullptr;
    throw ServiceError(ErrorCode::kInternal,
                       "registry: cannot open " + db_file.string() + ": " + msg);
  }
  sqlite3_busy_timeout(db_, 5000);
  exec("PRAGMA journal_mode=WAL");
  exec("PRAGMA synchronous=NORMAL");
  exec("PRAGMA foreign_keys=ON");
  exec(
      "CREATE TABLE IF NOT EXISTS runs ("
      " run_id TEXT PRIMARY KEY, name TEXT NOT NULL, state INTEGER NOT NULL,"
      " scene_toml TEXT NOT NULL, created_ms INTEGER NOT NULL, started_ms INTEGER NOT NULL,"
      " finished_ms INTEGER NOT NULL, step INTEGER NOT NULL, revolutions_done REAL NOT NULL,"
      " revolutions_planned REAL NOT NULL, particle_count INTEGER NOT NULL, omega REAL NOT NULL,"
      " threads INTEGER NOT NULL, last_error TEXT NOT NULL, final_digest TEXT NOT NULL,"
      " latest_checkpoint TEXT NOT NULL, queue_order INTEGER NOT NULL)");
  exec(
      "CREATE TABLE IF NOT EXISTS events ("
      " run_id TEXT NOT NULL REFERENCES runs(run_id), seq INTEGER NOT NULL,"
      " kind INTEGER NOT NULL, step INTEGER NOT NULL, revolutions REAL NOT NULL,"
      " message TEXT NOT NULL, time_ms INTEGER NOT NULL, state INTEGER NOT NULL,"
      " PRIMARY KEY (run_id, seq)) WITHOUT ROWID");
  exec(
      "CREATE TABLE IF NOT EXISTS samples ("
      " run_id TEXT NOT NULL REFERENCES runs(run_id), step INTEGER NOT NULL,"
      " time REAL NOT NULL, revolutions REAL NOT NULL, s_a REAL NOT NULL, s_r REAL NOT NULL,"
      " kinetic_energy REAL NOT NULL, bands INTEGER NOT NULL, psps REAL NOT NULL,"
      " axial_profile BLOB, radial_profile BLOB,"
      " PRIMARY KEY (run_id, step)) WITHOUT ROWID");
}

RunRegistry::~RunRegistry() {
  sqlite3_close(db_);
}

void RunRegistry::exec(const char* sql) const {
  char* err = nullptr;
  if (sqlite3_exec(db_, sql, nullptr, nullptr, &err) != SQLITE_OK) {
    std::string msg = err ? err : "unknown error";
    sqlite3_free(err);
    throw ServiceError(ErrorCode::kInternal, std::string("registry: ") + msg);
  }
}

bool RunRegistry::insert_run(const RunRecord& r) {
  std::lock_guard lk(mu_);
  Stmt s(db_, (std::string("INSERT OR IGNORE INTO runs (") + kRunColumns +
               ") VALUES (?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?)")
                  .c_str());
  bind_run(s, r);
  s.step();
  return sqlite3_changes(db_) == 1;
}

void RunRegistry::update_run(const RunRecord& r) {
  std::lock_guard lk(mu_);
  Stmt s(db_,
         "UPDATE runs SET name=?2, state=?3, scene_toml=?4, created_ms=?5, started_ms=?6,"
         " finished_ms=?7, step=?8, revolutions_done=?9, revolutions_planned=?10,"
         " particle_count=?11, omega=?12, threads=?13, last_error=?14, final_digest=?15,"
         " latest_checkpoint=?16, queue_order=?17 WHERE run_id=?1");
  bind_run(s, r);
  s.step();
}

std::optional<RunRecord> RunRegistry::get_run(const std::string& run_id) const {
  std::lock_guard lk(mu_);
  Stmt s(db_, (std::string("SELECT ") + kRunColumns + " FROM runs WHERE run_id=?").c_str());
  s.bind(1, run_id);
  if (!s.step()) return std::nullopt;
  return read_run(s);
}

std::vector<RunRecord> RunRegistry::list_runs() const {
  std::lock_guard lk(mu_);
  Stmt s(db_, (std::string("SELECT ") + kRunColumns +
               " FROM runs ORDER BY created_ms, queue_order, run_id")
                  .c_str());
  std::vector<RunRecord> out;
  while (s.step()) out.push_back(read_run(s));
  return out;
}

std::int64_t RunRegistry::max_queue_order() const {
  std::lock_guard lk(mu_);
  Stmt s(db_, "SELECT COALESCE(MAX(queue_order), 0) FROM runs");
  return s.step() ? s.i64(0) : 0;
}

EventRecord RunRegistry::append_event(const std::string& run_id, EventRecord e) {
  std::lock_guard lk(mu_);
  if (e.time_ms == 0) e.time_ms = now_ms();
  // One statement computes and inserts the next seq, so concurrent appends cannot collide.
  Stmt s(db_,
         "INSERT INTO events (run_id, seq, kind, step, revolutions, message, time_ms, state)"
         " SELECT ?1, COALESCE(MAX(seq), 0) + 1, ?2, ?3, ?4, ?5, ?6, ?7 FROM events"
         " WHERE run_id=?1 RETURNING seq");
  s.bind(1, run_id).bind(2, static_cast<int>(e.type)).bind(3, e.step).bind(4, e.revolutions);
  s.bind(5, e.message).bind(6, e.time_ms).bind(7, static_cast<int>(e.state));
  if (!s.step()) fail(db_, "append_event");
  e.seq = s.i64(0);
  while (s.step()) {
  }
  return e;
}

namespace {

// Rows of "SELECT seq, kind, step, revolutions, message, time_ms, state FROM events ...".
std::vector<EventRecord> read_events(Stmt& s) {
  std::vector<EventRecord> out;
  while (s.step()) {
    EventRecord e;
    e.seq = s.i64(0);
    e.type = static_cast<EventType>(s.i64(1));
    e.step = s.i64(2);
    e.revolutions = s.f64(3);
    e.message = s.text(4);
    e.time_ms = s.i64(5);
    e.state = run_state_from_int(static_cast<int>(s.i64(6))).value_or(RunState::kFailed);
    out.push_back(std::move(e));
  }
  return out;
}

}  // namespace

std::vector<EventRecord> RunRegistry::latest_events(const std::string& run_id, EventType type,
                                                    std::int64_t limit) const {
  std::lock_guard lk(mu_);
  Stmt s(db_,
         "SELECT seq, kind, step, revolutions, message, time_ms, state FROM events"
         " WHERE run_id=? AND kind=? ORDER BY seq DESC LIMIT ?");
  s.bind(1, run_id).bind(2, static_cast<int>(type)).bind(3, limit);
  return read_events(s);
}

std::vector<EventRecord> RunRegistry::events(const std::string& run_id, std::int64_t after_seq,
                                             std::int64_t limit) const {
  std::lock_guard lk(mu_);
  Stmt s(db_,
         "SELECT seq, kind, step, revolutions, message, time_ms, state FROM events"
         " WHERE run_id=? AND seq>? ORDER BY seq LIMIT ?");
  s.bind(1, run_id).bind(2, after_seq).bind(3, limit > 0 ? limit : std::int64_t{-1});
  return read_events(s);
}

std::vector<EventRecord> RunRegistry::events_from_step(const std::string& run_id,
                                                       std::int64_t min_step) const {
  std::lock_guard lk(mu_);
  Stmt s(db_,
         "SELECT seq, kind, step, revolutions, message, time_ms, state FROM events"
         " WHERE run_id=? AND step>=? ORDER BY seq");
  s.bind(1, run_id).bind(2, min_step);
  return read_events(s);
}

bool RunRegistry::has_event(const std::string& run_id, EventType type, std::int64_t step) const {
  std::lock_guard lk(mu_);
  Stmt s(db_, "SELECT 1 FROM events WHERE run_id=? AND kind=? AND step=? LIMIT 1");
  s.bind(1, run_id).bind(2, static_cast<int>(type)).bind(3, step);
  return s.step();
}

std::int64_t RunRegistry::last_event_seq(const std::string& run_id) const {
  std::lock_guard lk(mu_);
  Stmt s(db_, "SELECT COALESCE(MAX(seq), 0) FROM events WHERE run_id=?");
  s.bind(1, run_id);
  return s.step() ? s.i64(0) : 0;
}

void RunRegistry::put_sample(const std::string& run_id, const Sample& x) {
  std::lock_guard lk(mu_);
  Stmt s(db_,
         "INSERT OR REPLACE INTO samples (run_id, step, time, revolutions, s_a, s_r,"
         " kinetic_energy, bands, psps, axial_profile, radial_profile)"
         " VALUES (?,?,?,?,?,?,?,?,?,?,?)");
  s.bind(1, run_id).bind(2, x.step).bind(3, x.time).bind(4, x.revolutions).bind(5, x.s_a);
  s.bind(6, x.s_r).bind(7, x.kinetic_energy).bind(8, x.bands).bind(9, x.particle_steps_per_second);
  s.bind_blob(10, x.axial_profile).bind_blob(11, x.radial_profile);
  s.step();
}

void RunRegistry::delete_samples_after(const std::string& run_id, std::int64_t step) {
  std::lock_guard lk(mu_);
  Stmt s(db_, "DELETE FROM samples WHERE run_id=? AND step>?");
  s.bind(1, run_id).bind(2, step);
  s.step();
}

std::vector<Sample> RunRegistry::samples(const std::string& run_id, const SampleQuery& q) const {
  std::lock_guard lk(mu_);
  const char* sql = q.latest_only
                        ? "SELECT step, time, revolutions, s_a, s_r, kinetic_energy, bands, psps,"
                          " axial_profile, radial_profile FROM samples WHERE run_id=? AND step>?"
                          " ORDER BY step DESC LIMIT 1"
                        : "SELECT step, time, revolutions, s_a, s_r, kinetic_energy, bands, psps,"
                          " axial_profile, radial_profile FROM samples WHERE run_id=? AND step>?"
                          " ORDER BY step LIMIT ?";
  Stmt s(db_, sql);
  s.bind(1, run_id).bind(2, q.since_step);
  if (!q.latest_only) s.bind(3, q.limit > 0 ? q.limit : std::int64_t{-1});
  std::vector<Sample> out;
  while (s.step()) {
    Sample x;
    x.step = s.i64(0);
    x.time = s.f64(1);
    x.revolutions = s.f64(2);
    x.s_a = s.f64(3);
    x.s_r = s.f64(4);
    x.kinetic_energy = s.f64(5);
    x.bands = static_cast<int>(s.i64(6));
    x.particle_steps_per_second = s.f64(7);
    if (q.with_profiles) {
      x.axial_profile = s.doubles(8);
      x.radial_profile = s.doubles(9);
    }
    out.push_back(std::move(x));
  }
  return out;
}

std::int64_t RunRegistry::sample_count(const std::string& run_id) const {
  std::lock_guard lk(mu_);
  Stmt s(db_, "SELECT COUNT(*) FROM samples WHERE run_id=?");
  s.bind(1, run_id);
  return s.step() ? s.i64(0) : 0;
}

}  // namespace grancyl::server
