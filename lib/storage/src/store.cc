// The SQLite store. One connection, serialized by a mutex; every write inside
// BEGIN IMMEDIATE ... COMMIT (ROLLBACK on any failure).
#include "calib/storage/store.h"

#include <sqlite3.h>

#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_split.h"
#include "absl/strings/string_view.h"
#include "absl/synchronization/mutex.h"
#include "absl/time/clock.h"

namespace calib::storage {
namespace {

constexpr char kScanCodec[] = "shuffle4+zlib";

// Migration i (1-based) brings the schema from version i-1 to i.
const char* const kMigrations[] = {
    // 1: the initial schema.
    R"sql(
CREATE TABLE robots (
  name TEXT PRIMARY KEY,
  model_text TEXT NOT NULL,
  description TEXT NOT NULL DEFAULT '',
  create_time_ms INTEGER NOT NULL
);
CREATE TABLE sessions (
  seq INTEGER PRIMARY KEY AUTOINCREMENT,
  session_id TEXT NOT NULL UNIQUE,
  display_name TEXT NOT NULL DEFAULT '',
  robot_model TEXT NOT NULL,
  joint_count INTEGER NOT NULL,
  jig_leg_length_mm REAL NOT NULL,
  create_time_ms INTEGER NOT NULL
);
CREATE TABLE captures (
  session_id TEXT NOT NULL REFERENCES sessions(session_id) ON DELETE CASCADE,
  pose_id INTEGER NOT NULL,
  joints_deg TEXT NOT NULL,
  source INTEGER NOT NULL,
  state INTEGER NOT NULL,
  rejection_reason TEXT NOT NULL DEFAULT '',
  apex_x_mm REAL NOT NULL,
  apex_y_mm REAL NOT NULL,
  apex_z_mm REAL NOT NULL,
  feature_data BLOB,
  point_count INTEGER NOT NULL DEFAULT 0,
  create_time_ms INTEGER NOT NULL,
  PRIMARY KEY (session_id, pose_id)
);
CREATE TABLE scans (
  session_id TEXT NOT NULL,
  pose_id INTEGER NOT NULL,
  codec TEXT NOT NULL,
  raw_size INTEGER NOT NULL,
  data BLOB NOT NULL,
  PRIMARY KEY (session_id, pose_id),
  FOREIGN KEY (session_id, pose_id) REFERENCES captures(session_id, pose_id)
    ON DELETE CASCADE
);
CREATE TABLE jobs (
  seq INTEGER PRIMARY KEY AUTOINCREMENT,
  job_id TEXT NOT NULL UNIQUE,
  session_id TEXT NOT NULL REFERENCES sessions(session_id) ON DELETE CASCADE,
  display_name TEXT NOT NULL DEFAULT '',
  state INTEGER NOT NULL,
  request_data BLOB,
  error_code INTEGER NOT NULL DEFAULT 0,
  error_message TEXT NOT NULL DEFAULT '',
  iteration INTEGER NOT NULL DEFAULT 0,
  max_iterations INTEGER NOT NULL DEFAULT 0,
  rms_mm REAL NOT NULL DEFAULT 0,
  stage TEXT NOT NULL DEFAULT '',
  attempt INTEGER NOT NULL DEFAULT 0,
  capture_count INTEGER NOT NULL DEFAULT 0,
  create_time_ms INTEGER NOT NULL,
  start_time_ms INTEGER NOT NULL DEFAULT 0,
  end_time_ms INTEGER NOT NULL DEFAULT 0,
  cancel_requested INTEGER NOT NULL DEFAULT 0
);
CREATE TABLE results (
  job_id TEXT PRIMARY KEY REFERENCES jobs(job_id) ON DELETE CASCADE,
  result_data BLOB,
  result_json TEXT NOT NULL DEFAULT ''
);
)sql",
    // 2: indexes for the job runner's state queries and per-session job listings.
    R"sql(
CREATE INDEX jobs_by_state ON jobs(state, seq);
CREATE INDEX jobs_by_session ON jobs(session_id, seq);
)sql",
};
static_assert(std::size(kMigrations) == kLatestSchemaVersion, "one migration per schema version");

int64_t NowMs() { return absl::ToUnixMillis(absl::Now()); }

absl::Status SqlError(sqlite3* db, absl::string_view what) {
  return absl::InternalError(absl::StrCat("storage: ", what, ": ", sqlite3_errmsg(db)));
}

// A prepared statement (RAII).
class Stmt {
 public:
  Stmt() = default;
  Stmt(sqlite3* db, sqlite3_stmt* stmt) : db_(db), stmt_(stmt) {}
  Stmt(Stmt&& o) noexcept : db_(o.db_), stmt_(std::exchange(o.stmt_, nullptr)) {}
  Stmt& operator=(Stmt&& o) noexcept {
    if (this != &o) {
      if (stmt_ != nullptr) sqlite3_finalize(stmt_);
      db_ = o.db_;
      stmt_ = std::exchange(o.stmt_, nullptr);
    }
    return *this;
  }
  ~Stmt() {
    if (stmt_ != nullptr) sqlite3_finalize(stmt_);
  }

  Stmt& Bind(int i, int64_t v) {
    Check(sqlite3_bind_int64(stmt_, i, v));
    return *this;
  }
  Stmt& Bind(int i, int v) { return Bind(i, static_cast<int64_t>(v)); }
  Stmt& Bind(int i, double v) {
    Check(sqlite3_bind_double(stmt_, i, v));
    return *this;
  }
  Stmt& Bind(int i, const std::string& v) {
    Check(sqlite3_bind_text(stmt_, i, v.data(), static_cast<int>(v.size()), SQLITE_TRANSIENT));
    return *this;
  }
  Stmt& BindBlob(int i, const std::string& v) {
    Check(sqlite3_bind_blob64(stmt_, i, v.data(), v.size(), SQLITE_TRANSIENT));
    return *this;
  }

  // True when a row is available, false when done.
  absl::StatusOr<bool> Step() {
    if (bind_rc_ != SQLITE_OK) return SqlError(db_, "bind");
    const int rc = sqlite3_step(stmt_);
    if (rc == SQLITE_ROW) return true;
    if (rc == SQLITE_DONE) return false;
    if (rc == SQLITE_BUSY) {
      return absl::UnavailableError(
          absl::StrCat("storage: database is locked by another process: ", sqlite3_errmsg(db_)));
    }
    return SqlError(db_, "step");
  }
  absl::Status Run() {
    absl::StatusOr<bool> row = Step();
    return row.ok() ? absl::OkStatus() : row.status();
  }

  int64_t Int(int c) const { return sqlite3_column_int64(stmt_, c); }
  double Double(int c) const { return sqlite3_column_double(stmt_, c); }
  std::string Text(int c) const {
    const unsigned char* t = sqlite3_column_text(stmt_, c);
    return t == nullptr ? std::string()
                        : std::string(reinterpret_cast<const char*>(t),
                                      static_cast<std::size_t>(sqlite3_column_bytes(stmt_, c)));
  }
  std::string Blob(int c) const {
    const void* b = sqlite3_column_blob(stmt_, c);
    return b == nullptr ? std::string()
                        : std::string(static_cast<const char*>(b),
                                      static_cast<std::size_t>(sqlite3_column_bytes(stmt_, c)));
  }

 private:
  void Check(int rc) {
    if (rc != SQLITE_OK && bind_rc_ == SQLITE_OK) bind_rc_ = rc;
  }
  sqlite3* db_ = nullptr;
  sqlite3_stmt* stmt_ = nullptr;
  int bind_rc_ = SQLITE_OK;
};

std::string JoinJoints(const std::vector<double>& joints) {
  return absl::StrJoin(joints, ",", [](std::string* out, double v) {
    absl::StrAppend(out, absl::StrFormat("%.17g", v));
  });
}

absl::StatusOr<std::vector<double>> SplitJoints(const std::string& text) {
  std::vector<double> out;
  if (text.empty()) return out;
  for (absl::string_view part : absl::StrSplit(text, ',')) {
    double v = 0;
    if (!absl::SimpleAtod(part, &v)) {
      return absl::DataLossError(absl::StrCat("storage: corrupt joint list '", text, "'"));
    }
    out.push_back(v);
  }
  return out;
}

absl::StatusOr<int64_t> ParseToken(const std::string& token) {
  int64_t v = 0;
  if (!absl::SimpleAtoi(token, &v) || v < 0) {
    return absl::InvalidArgumentError(absl::StrCat(
        "page_token '", token,
        "' is not valid: pass the next_page_token of the previous response unchanged"));
  }
  return v;
}

absl::Status CheckPageSize(int page_size) {
  if (page_size < 1 || page_size > 1000) {
    return absl::InvalidArgumentError(
        absl::StrFormat("page_size %d is not in [1, 1000]", page_size));
  }
  return absl::OkStatus();
}

constexpr char kSessionColumns[] =
    "s.seq, s.session_id, s.display_name, s.robot_model, s.joint_count, "
    "s.jig_leg_length_mm, s.create_time_ms, "
    "(SELECT COUNT(*) FROM captures c WHERE c.session_id = s.session_id), "
    "(SELECT COUNT(*) FROM captures c WHERE c.session_id = s.session_id AND c.state = 1)";

SessionRecord ReadSession(const Stmt& s) {
  SessionRecord r;
  r.session_id = s.Text(1);
  r.display_name = s.Text(2);
  r.robot_model = s.Text(3);
  r.joint_count = static_cast<int>(s.Int(4));
  r.jig_leg_length_mm = s.Double(5);
  r.create_time_ms = s.Int(6);
  r.capture_count = static_cast<int>(s.Int(7));
  r.accepted_capture_count = static_cast<int>(s.Int(8));
  return r;
}

constexpr char kCaptureColumns[] =
    "session_id, pose_id, joints_deg, source, state, rejection_reason, apex_x_mm, "
    "apex_y_mm, apex_z_mm, feature_data, point_count, create_time_ms";

absl::StatusOr<CaptureRecord> ReadCapture(const Stmt& s) {
  CaptureRecord r;
  r.session_id = s.Text(0);
  r.pose_id = static_cast<int>(s.Int(1));
  absl::StatusOr<std::vector<double>> joints = SplitJoints(s.Text(2));
  if (!joints.ok()) return joints.status();
  r.joints_deg = *std::move(joints);
  r.source = static_cast<CaptureSource>(s.Int(3));
  r.state = static_cast<CaptureState>(s.Int(4));
  r.rejection_reason = s.Text(5);
  r.apex_mm[0] = s.Double(6);
  r.apex_mm[1] = s.Double(7);
  r.apex_mm[2] = s.Double(8);
  r.feature_data = s.Blob(9);
  r.point_count = s.Int(10);
  r.create_time_ms = s.Int(11);
  return r;
}

constexpr char kJobColumns[] =
    "seq, job_id, session_id, display_name, state, request_data, error_code, "
    "error_message, iteration, max_iterations, rms_mm, stage, attempt, capture_count, "
    "create_time_ms, start_time_ms, end_time_ms, cancel_requested";

JobRecord ReadJob(const Stmt& s) {
  JobRecord r;
  r.job_id = s.Text(1);
  r.session_id = s.Text(2);
  r.display_name = s.Text(3);
  r.state = static_cast<JobState>(s.Int(4));
  r.request_data = s.Blob(5);
  r.error_code = static_cast<int>(s.Int(6));
  r.error_message = s.Text(7);
  r.iteration = static_cast<int>(s.Int(8));
  r.max_iterations = static_cast<int>(s.Int(9));
  r.rms_mm = s.Double(10);
  r.stage = s.Text(11);
  r.attempt = static_cast<int>(s.Int(12));
  r.capture_count = static_cast<int>(s.Int(13));
  r.create_time_ms = s.Int(14);
  r.start_time_ms = s.Int(15);
  r.end_time_ms = s.Int(16);
  r.cancel_requested = s.Int(17) != 0;
  return r;
}

// Reads a page of a query that selects page_size + 1 rows, newest first, with the row's seq
// in column 0: at most page_size records, and a next_page_token (the seq of the last one
// returned) when there are more.
template <typename Record>
absl::StatusOr<Page<Record>> ReadSeqPage(Stmt& s, int page_size, Record (*read_row)(const Stmt&)) {
  Page<Record> page;
  int64_t last_seq = 0;
  while (true) {
    absl::StatusOr<bool> row = s.Step();
    if (!row.ok()) return row.status();
    if (!*row) break;
    if (static_cast<int>(page.items.size()) == page_size) {
      page.next_page_token = absl::StrCat(last_seq);
      break;
    }
    last_seq = s.Int(0);
    page.items.push_back(read_row(s));
  }
  return page;
}

}  // namespace

bool IsTerminal(JobState state) {
  return state == JobState::kSucceeded || state == JobState::kFailed ||
         state == JobState::kCancelled;
}

const char* JobStateName(JobState state) {
  switch (state) {
    case JobState::kQueued:
      return "QUEUED";
    case JobState::kRunning:
      return "RUNNING";
    case JobState::kSucceeded:
      return "SUCCEEDED";
    case JobState::kFailed:
      return "FAILED";
    case JobState::kCancelled:
      return "CANCELLED";
  }
  return "UNKNOWN";
}

absl::Status OpenOptions::Validate() const {
  if (target_schema_version < 1 || target_schema_version > kLatestSchemaVersion) {
    return absl::InvalidArgumentError(
        absl::StrFormat("OpenOptions.target_schema_version %d is not in [1, %d]",
                        target_schema_version, kLatestSchemaVersion));
  }
  if (busy_timeout_ms < 0) {
    return absl::InvalidArgumentError(
        absl::StrFormat("OpenOptions.busy_timeout_ms %d is negative", busy_timeout_ms));
  }
  if (scan_compression_level < 1 || scan_compression_level > 9) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "OpenOptions.scan_compression_level %d is not in [1, 9]", scan_compression_level));
  }
  return absl::OkStatus();
}

struct Store::Impl {
  sqlite3* db = nullptr;
  OpenOptions options;
  absl::Mutex mu;
  // Failure injection (tests): fail before statement `fail_at` of the next write.
  int fail_at = -1;
  int statement_index = 0;
  bool in_write = false;

  ~Impl() {
    if (db != nullptr) sqlite3_close_v2(db);
  }

  absl::StatusOr<Stmt> Prepare(absl::string_view sql) {
    if (in_write && fail_at >= 0 && statement_index++ == fail_at) {
      fail_at = -1;
      return absl::InternalError(
          absl::StrCat("storage: injected failure before statement: ", sql.substr(0, 40)));
    }
    sqlite3_stmt* stmt = nullptr;
    const int rc = sqlite3_prepare_v2(db, sql.data(), static_cast<int>(sql.size()), &stmt, nullptr);
    if (rc != SQLITE_OK) return SqlError(db, absl::StrCat("prepare '", sql, "'"));
    return Stmt(db, stmt);
  }

  absl::Status Exec(const std::string& sql) {
    char* err = nullptr;
    if (sqlite3_exec(db, sql.c_str(), nullptr, nullptr, &err) != SQLITE_OK) {
      absl::Status s =
          absl::InternalError(absl::StrCat("storage: ", err != nullptr ? err : sqlite3_errmsg(db)));
      sqlite3_free(err);
      return s;
    }
    return absl::OkStatus();
  }

  // Runs `body` in one write transaction; rolls back when it (or COMMIT) fails.
  absl::Status Write(const std::function<absl::Status()>& body) {
    if (absl::Status s = Exec("BEGIN IMMEDIATE"); !s.ok()) return s;
    in_write = true;
    statement_index = 0;
    absl::Status status = body();
    in_write = false;
    if (status.ok()) status = Exec("COMMIT");
    if (!status.ok()) {
      Exec("ROLLBACK").IgnoreError();
    }
    return status;
  }

  absl::StatusOr<int> Version() {
    absl::StatusOr<Stmt> s = Prepare("SELECT MAX(version) FROM schema_version");
    if (!s.ok()) return s.status();
    absl::StatusOr<bool> row = s->Step();
    if (!row.ok()) return row.status();
    return *row ? static_cast<int>(s->Int(0)) : 0;
  }

  absl::StatusOr<bool> SessionExists(const std::string& id) {
    absl::StatusOr<Stmt> s = Prepare("SELECT 1 FROM sessions WHERE session_id = ?");
    if (!s.ok()) return s.status();
    s->Bind(1, id);
    return s->Step();
  }

  absl::StatusOr<JobRecord> LoadJob(const std::string& job_id) {
    absl::StatusOr<Stmt> s =
        Prepare(absl::StrCat("SELECT ", kJobColumns, " FROM jobs WHERE job_id = ?"));
    if (!s.ok()) return s.status();
    s->Bind(1, job_id);
    absl::StatusOr<bool> row = s->Step();
    if (!row.ok()) return row.status();
    if (!*row) {
      return absl::NotFoundError(
          absl::StrCat("job '", job_id, "' not found (ListJobs shows the known jobs)"));
    }
    return ReadJob(*s);
  }
};

Store::Store(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Store::~Store() = default;

absl::StatusOr<std::unique_ptr<Store>> Store::Open(const std::string& path,
                                                   const OpenOptions& options) {
  if (absl::Status s = options.Validate(); !s.ok()) return s;
  auto impl = std::make_unique<Impl>();
  impl->options = options;
  const int flags = SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_FULLMUTEX;
  if (sqlite3_open_v2(path.c_str(), &impl->db, flags, nullptr) != SQLITE_OK) {
    absl::Status s = absl::InternalError(
        absl::StrCat("storage: cannot open database '", path,
                     "': ", impl->db != nullptr ? sqlite3_errmsg(impl->db) : "out of memory",
                     " (check that the data directory exists and is writable)"));
    return s;
  }
  sqlite3_busy_timeout(impl->db, options.busy_timeout_ms);
  sqlite3_extended_result_codes(impl->db, 1);
  for (const char* pragma :
       {"PRAGMA journal_mode=WAL", "PRAGMA synchronous=NORMAL", "PRAGMA foreign_keys=ON"}) {
    if (absl::Status s = impl->Exec(pragma); !s.ok()) {
      return absl::InternalError(absl::StrCat("storage: '", path, "': ", s.message()));
    }
  }
  if (absl::Status s =
          impl->Exec("CREATE TABLE IF NOT EXISTS schema_version (version INTEGER PRIMARY KEY, "
                     "applied_time_ms INTEGER NOT NULL)");
      !s.ok()) {
    return absl::InternalError(absl::StrCat("storage: '", path, "': ", s.message()));
  }
  absl::StatusOr<int> version = impl->Version();
  if (!version.ok()) return version.status();
  if (*version > kLatestSchemaVersion) {
    return absl::FailedPreconditionError(absl::StrFormat(
        "database '%s' has schema version %d, newer than this build supports (%d): run "
        "a newer calibd or point --data-dir elsewhere",
        path, *version, kLatestSchemaVersion));
  }
  for (int v = *version + 1; v <= options.target_schema_version; ++v) {
    absl::Status s = impl->Write([&]() -> absl::Status {
      if (absl::Status e = impl->Exec(kMigrations[v - 1]); !e.ok()) return e;
      absl::StatusOr<Stmt> ins =
          impl->Prepare("INSERT INTO schema_version(version, applied_time_ms) VALUES(?, ?)");
      if (!ins.ok()) return ins.status();
      ins->Bind(1, v).Bind(2, NowMs());
      return ins->Run();
    });
    if (!s.ok()) {
      return absl::InternalError(
          absl::StrFormat("storage: migration to schema version %d of "
                          "'%s' failed: %s",
                          v, path, s.message()));
    }
  }
  return std::unique_ptr<Store>(new Store(std::move(impl)));
}

absl::StatusOr<int> Store::SchemaVersion() {
  absl::MutexLock lock(&impl_->mu);
  return impl_->Version();
}

void Store::FailNextWriteForTesting(int statement_index) {
  absl::MutexLock lock(&impl_->mu);
  impl_->fail_at = statement_index;
}

// --- Robots ------------------------------------------------------------------------

absl::Status Store::CreateRobot(const RobotRecord& robot) {
  if (robot.name.empty()) return absl::InvalidArgumentError("robot model name is empty");
  absl::MutexLock lock(&impl_->mu);
  return impl_->Write([&]() -> absl::Status {
    absl::StatusOr<Stmt> q = impl_->Prepare("SELECT 1 FROM robots WHERE name = ?");
    if (!q.ok()) return q.status();
    q->Bind(1, robot.name);
    absl::StatusOr<bool> row = q->Step();
    if (!row.ok()) return row.status();
    if (*row) {
      return absl::AlreadyExistsError(
          absl::StrCat("robot model '", robot.name, "' already exists: choose another name"));
    }
    absl::StatusOr<Stmt> s = impl_->Prepare(
        "INSERT INTO robots(name, model_text, description, create_time_ms) "
        "VALUES(?, ?, ?, ?)");
    if (!s.ok()) return s.status();
    s->Bind(1, robot.name).Bind(2, robot.model_text).Bind(3, robot.description);
    s->Bind(4, robot.create_time_ms != 0 ? robot.create_time_ms : NowMs());
    return s->Run();
  });
}

absl::StatusOr<RobotRecord> Store::GetRobot(const std::string& name) {
  absl::MutexLock lock(&impl_->mu);
  absl::StatusOr<Stmt> s = impl_->Prepare(
      "SELECT name, model_text, description, create_time_ms FROM robots WHERE name = ?");
  if (!s.ok()) return s.status();
  s->Bind(1, name);
  absl::StatusOr<bool> row = s->Step();
  if (!row.ok()) return row.status();
  if (!*row) return absl::NotFoundError(absl::StrCat("robot model '", name, "' not found"));
  return RobotRecord{s->Text(0), s->Text(1), s->Text(2), s->Int(3)};
}

absl::StatusOr<std::vector<RobotRecord>> Store::ListRobots() {
  absl::MutexLock lock(&impl_->mu);
  absl::StatusOr<Stmt> s = impl_->Prepare(
      "SELECT name, model_text, description, create_time_ms FROM robots ORDER BY name");
  if (!s.ok()) return s.status();
  std::vector<RobotRecord> out;
  while (true) {
    absl::StatusOr<bool> row = s->Step();
    if (!row.ok()) return row.status();
    if (!*row) break;
    out.push_back(RobotRecord{s->Text(0), s->Text(1), s->Text(2), s->Int(3)});
  }
  return out;
}

// --- Sessions ----------------------------------------------------------------------

absl::StatusOr<SessionRecord> Store::CreateSession(const SessionRecord& session, int max_sessions) {
  if (session.robot_model.empty()) {
    return absl::InvalidArgumentError("session robot_model is empty");
  }
  if (session.joint_count <= 0) {
    return absl::InvalidArgumentError(
        absl::StrFormat("session joint_count %d must be positive", session.joint_count));
  }
  absl::MutexLock lock(&impl_->mu);
  SessionRecord out = session;
  absl::Status status = impl_->Write([&]() -> absl::Status {
    if (max_sessions > 0) {
      absl::StatusOr<Stmt> c = impl_->Prepare("SELECT COUNT(*) FROM sessions");
      if (!c.ok()) return c.status();
      if (absl::StatusOr<bool> row = c->Step(); !row.ok()) return row.status();
      if (c->Int(0) >= max_sessions) {
        return absl::ResourceExhaustedError(
            absl::StrFormat("the server holds %d sessions, its limit (max_sessions %d): delete old "
                            "sessions or raise the limit",
                            c->Int(0), max_sessions));
      }
    }
    absl::StatusOr<Stmt> n = impl_->Prepare(
        "SELECT COALESCE((SELECT seq FROM sqlite_sequence WHERE name = 'sessions'), 0) + 1");
    if (!n.ok()) return n.status();
    if (absl::StatusOr<bool> row = n->Step(); !row.ok()) return row.status();
    const int64_t seq = n->Int(0);
    out.session_id = absl::StrFormat("s-%06d", seq);
    out.create_time_ms = NowMs();
    absl::StatusOr<Stmt> s = impl_->Prepare(
        "INSERT INTO sessions(seq, session_id, display_name, robot_model, joint_count, "
        "jig_leg_length_mm, create_time_ms) VALUES(?, ?, ?, ?, ?, ?, ?)");
    if (!s.ok()) return s.status();
    s->Bind(1, seq).Bind(2, out.session_id).Bind(3, out.display_name);
    s->Bind(4, out.robot_model).Bind(5, out.joint_count).Bind(6, out.jig_leg_length_mm);
    s->Bind(7, out.create_time_ms);
    return s->Run();
  });
  if (!status.ok()) return status;
  out.capture_count = 0;
  out.accepted_capture_count = 0;
  return out;
}

absl::StatusOr<SessionRecord> Store::GetSession(const std::string& session_id) {
  absl::MutexLock lock(&impl_->mu);
  absl::StatusOr<Stmt> s = impl_->Prepare(
      absl::StrCat("SELECT ", kSessionColumns, " FROM sessions s WHERE s.session_id = ?"));
  if (!s.ok()) return s.status();
  s->Bind(1, session_id);
  absl::StatusOr<bool> row = s->Step();
  if (!row.ok()) return row.status();
  if (!*row) {
    return absl::NotFoundError(absl::StrCat("session '", session_id,
                                            "' not found (ListSessions shows the known sessions)"));
  }
  return ReadSession(*s);
}

absl::StatusOr<Page<SessionRecord>> Store::ListSessions(int page_size,
                                                        const std::string& page_token) {
  if (absl::Status s = CheckPageSize(page_size); !s.ok()) return s;
  int64_t before = std::numeric_limits<int64_t>::max();
  if (!page_token.empty()) {
    absl::StatusOr<int64_t> t = ParseToken(page_token);
    if (!t.ok()) return t.status();
    before = *t;
  }
  absl::MutexLock lock(&impl_->mu);
  absl::StatusOr<Stmt> s = impl_->Prepare(absl::StrCat(
      "SELECT ", kSessionColumns, " FROM sessions s WHERE s.seq < ? ORDER BY s.seq DESC LIMIT ?"));
  if (!s.ok()) return s.status();
  s->Bind(1, before).Bind(2, page_size + 1);
  return ReadSeqPage<SessionRecord>(*s, page_size, ReadSession);
}

absl::Status Store::DeleteSession(const std::string& session_id) {
  absl::MutexLock lock(&impl_->mu);
  return impl_->Write([&]() -> absl::Status {
    absl::StatusOr<bool> exists = impl_->SessionExists(session_id);
    if (!exists.ok()) return exists.status();
    if (!*exists) return absl::NotFoundError(absl::StrCat("session '", session_id, "' not found"));
    absl::StatusOr<Stmt> a =
        impl_->Prepare("SELECT job_id FROM jobs WHERE session_id = ? AND state IN (1, 2) LIMIT 1");
    if (!a.ok()) return a.status();
    a->Bind(1, session_id);
    absl::StatusOr<bool> row = a->Step();
    if (!row.ok()) return row.status();
    if (*row) {
      return absl::FailedPreconditionError(
          absl::StrCat("session '", session_id, "' has an active job '", a->Text(0),
                       "': cancel it (CancelJob) and wait until it is done, then delete"));
    }
    absl::StatusOr<Stmt> d = impl_->Prepare("DELETE FROM sessions WHERE session_id = ?");
    if (!d.ok()) return d.status();
    d->Bind(1, session_id);
    return d->Run();
  });
}

// --- Captures ----------------------------------------------------------------------

absl::StatusOr<CaptureRecord> Store::CreateCapture(const CaptureRecord& capture,
                                                   absl::string_view scan_xyz_f32) {
  if (capture.pose_id < 0) {
    return absl::InvalidArgumentError(
        absl::StrFormat("pose_id %d is negative: pose ids are >= 0", capture.pose_id));
  }
  // Compress outside the lock: it is the slow part.
  std::string compressed;
  if (!scan_xyz_f32.empty()) {
    absl::StatusOr<std::string> c =
        CompressScan(scan_xyz_f32, impl_->options.scan_compression_level);
    if (!c.ok()) return c.status();
    compressed = *std::move(c);
  }
  CaptureRecord out = capture;
  out.create_time_ms = NowMs();
  absl::MutexLock lock(&impl_->mu);
  absl::Status status = impl_->Write([&]() -> absl::Status {
    absl::StatusOr<bool> exists = impl_->SessionExists(capture.session_id);
    if (!exists.ok()) return exists.status();
    if (!*exists) {
      return absl::NotFoundError(absl::StrCat("session '", capture.session_id, "' not found"));
    }
    absl::StatusOr<Stmt> q =
        impl_->Prepare("SELECT state FROM captures WHERE session_id = ? AND pose_id = ?");
    if (!q.ok()) return q.status();
    q->Bind(1, capture.session_id).Bind(2, capture.pose_id);
    absl::StatusOr<bool> row = q->Step();
    if (!row.ok()) return row.status();
    if (*row) {
      if (static_cast<CaptureState>(q->Int(0)) != CaptureState::kRejected) {
        return absl::AlreadyExistsError(
            absl::StrFormat("session '%s' already has an accepted capture at pose_id %d: delete it "
                            "(DeleteCapture) to replace it, or use another pose_id",
                            capture.session_id, capture.pose_id));
      }
      absl::StatusOr<Stmt> d =
          impl_->Prepare("DELETE FROM captures WHERE session_id = ? AND pose_id = ?");
      if (!d.ok()) return d.status();
      d->Bind(1, capture.session_id).Bind(2, capture.pose_id);
      if (absl::Status s = d->Run(); !s.ok()) return s;
    }
    absl::StatusOr<Stmt> s = impl_->Prepare(absl::StrCat("INSERT INTO captures(", kCaptureColumns,
                                                         ") VALUES(?,?,?,?,?,?,?,?,?,?,?,?)"));
    if (!s.ok()) return s.status();
    s->Bind(1, out.session_id).Bind(2, out.pose_id).Bind(3, JoinJoints(out.joints_deg));
    s->Bind(4, static_cast<int>(out.source)).Bind(5, static_cast<int>(out.state));
    s->Bind(6, out.rejection_reason).Bind(7, out.apex_mm[0]).Bind(8, out.apex_mm[1]);
    s->Bind(9, out.apex_mm[2]).BindBlob(10, out.feature_data).Bind(11, out.point_count);
    s->Bind(12, out.create_time_ms);
    if (absl::Status e = s->Run(); !e.ok()) return e;
    if (!scan_xyz_f32.empty()) {
      absl::StatusOr<Stmt> sc = impl_->Prepare(
          "INSERT INTO scans(session_id, pose_id, codec, raw_size, data) "
          "VALUES(?, ?, ?, ?, ?)");
      if (!sc.ok()) return sc.status();
      sc->Bind(1, out.session_id).Bind(2, out.pose_id).Bind(3, std::string(kScanCodec));
      sc->Bind(4, static_cast<int64_t>(scan_xyz_f32.size())).BindBlob(5, compressed);
      if (absl::Status e = sc->Run(); !e.ok()) return e;
    }
    return absl::OkStatus();
  });
  if (!status.ok()) return status;
  return out;
}

absl::StatusOr<CaptureRecord> Store::GetCapture(const std::string& session_id, int pose_id) {
  absl::MutexLock lock(&impl_->mu);
  absl::StatusOr<Stmt> s = impl_->Prepare(absl::StrCat(
      "SELECT ", kCaptureColumns, " FROM captures WHERE session_id = ? AND pose_id = ?"));
  if (!s.ok()) return s.status();
  s->Bind(1, session_id).Bind(2, pose_id);
  absl::StatusOr<bool> row = s->Step();
  if (!row.ok()) return row.status();
  if (!*row) {
    absl::StatusOr<bool> exists = impl_->SessionExists(session_id);
    if (exists.ok() && !*exists) {
      return absl::NotFoundError(absl::StrCat("session '", session_id, "' not found"));
    }
    return absl::NotFoundError(
        absl::StrFormat("session '%s' has no capture at pose_id %d", session_id, pose_id));
  }
  return ReadCapture(*s);
}

absl::StatusOr<Page<CaptureRecord>> Store::ListCaptures(const std::string& session_id,
                                                        int page_size,
                                                        const std::string& page_token) {
  if (absl::Status s = CheckPageSize(page_size); !s.ok()) return s;
  int64_t after = -1;
  if (!page_token.empty()) {
    absl::StatusOr<int64_t> t = ParseToken(page_token);
    if (!t.ok()) return t.status();
    after = *t;
  }
  absl::MutexLock lock(&impl_->mu);
  absl::StatusOr<bool> exists = impl_->SessionExists(session_id);
  if (!exists.ok()) return exists.status();
  if (!*exists) return absl::NotFoundError(absl::StrCat("session '", session_id, "' not found"));
  absl::StatusOr<Stmt> s = impl_->Prepare(
      absl::StrCat("SELECT ", kCaptureColumns,
                   " FROM captures WHERE session_id = ? AND pose_id > ? ORDER BY pose_id "
                   "LIMIT ?"));
  if (!s.ok()) return s.status();
  s->Bind(1, session_id).Bind(2, after).Bind(3, page_size + 1);
  Page<CaptureRecord> page;
  while (true) {
    absl::StatusOr<bool> row = s->Step();
    if (!row.ok()) return row.status();
    if (!*row) break;
    if (static_cast<int>(page.items.size()) == page_size) {
      page.next_page_token = absl::StrCat(page.items.back().pose_id);
      break;
    }
    absl::StatusOr<CaptureRecord> c = ReadCapture(*s);
    if (!c.ok()) return c.status();
    page.items.push_back(*std::move(c));
  }
  return page;
}

absl::StatusOr<std::vector<CaptureRecord>> Store::ListAcceptedCaptures(
    const std::string& session_id) {
  absl::MutexLock lock(&impl_->mu);
  absl::StatusOr<bool> exists = impl_->SessionExists(session_id);
  if (!exists.ok()) return exists.status();
  if (!*exists) return absl::NotFoundError(absl::StrCat("session '", session_id, "' not found"));
  absl::StatusOr<Stmt> s = impl_->Prepare(
      absl::StrCat("SELECT ", kCaptureColumns,
                   " FROM captures WHERE session_id = ? AND state = 1 ORDER BY pose_id"));
  if (!s.ok()) return s.status();
  s->Bind(1, session_id);
  std::vector<CaptureRecord> out;
  while (true) {
    absl::StatusOr<bool> row = s->Step();
    if (!row.ok()) return row.status();
    if (!*row) break;
    absl::StatusOr<CaptureRecord> c = ReadCapture(*s);
    if (!c.ok()) return c.status();
    out.push_back(*std::move(c));
  }
  return out;
}

absl::StatusOr<std::string> Store::GetCaptureScan(const std::string& session_id, int pose_id) {
  std::string codec;
  std::string data;
  int64_t raw_size = 0;
  {
    absl::MutexLock lock(&impl_->mu);
    absl::StatusOr<Stmt> s = impl_->Prepare(
        "SELECT codec, raw_size, data FROM scans WHERE session_id = ? AND pose_id = ?");
    if (!s.ok()) return s.status();
    s->Bind(1, session_id).Bind(2, pose_id);
    absl::StatusOr<bool> row = s->Step();
    if (!row.ok()) return row.status();
    if (!*row) {
      return absl::NotFoundError(absl::StrFormat(
          "session '%s' has no stored scan at pose_id %d (no such capture, or it was "
          "added from a measured apex)",
          session_id, pose_id));
    }
    codec = s->Text(0);
    raw_size = s->Int(1);
    data = s->Blob(2);
  }
  if (codec != kScanCodec) {
    return absl::DataLossError(absl::StrCat("stored scan has unknown codec '", codec, "'"));
  }
  return DecompressScan(data, raw_size);
}

absl::Status Store::DeleteCapture(const std::string& session_id, int pose_id) {
  absl::MutexLock lock(&impl_->mu);
  return impl_->Write([&]() -> absl::Status {
    absl::StatusOr<Stmt> d =
        impl_->Prepare("DELETE FROM captures WHERE session_id = ? AND pose_id = ?");
    if (!d.ok()) return d.status();
    d->Bind(1, session_id).Bind(2, pose_id);
    if (absl::Status s = d->Run(); !s.ok()) return s;
    if (sqlite3_changes(impl_->db) == 0) {
      return absl::NotFoundError(
          absl::StrFormat("session '%s' has no capture at pose_id %d", session_id, pose_id));
    }
    return absl::OkStatus();
  });
}

absl::StatusOr<CaptureRecord> Store::UpdateCaptureFeature(const CaptureRecord& update) {
  absl::MutexLock lock(&impl_->mu);
  absl::Status status = impl_->Write([&]() -> absl::Status {
    absl::StatusOr<Stmt> s = impl_->Prepare(
        "UPDATE captures SET state = ?, rejection_reason = ?, apex_x_mm = ?, apex_y_mm = ?, "
        "apex_z_mm = ?, feature_data = ? WHERE session_id = ? AND pose_id = ?");
    if (!s.ok()) return s.status();
    s->Bind(1, static_cast<int>(update.state)).Bind(2, update.rejection_reason);
    s->Bind(3, update.apex_mm[0]).Bind(4, update.apex_mm[1]).Bind(5, update.apex_mm[2]);
    s->BindBlob(6, update.feature_data).Bind(7, update.session_id).Bind(8, update.pose_id);
    if (absl::Status e = s->Run(); !e.ok()) return e;
    if (sqlite3_changes(impl_->db) == 0) {
      return absl::NotFoundError(absl::StrFormat("session '%s' has no capture at pose_id %d",
                                                 update.session_id, update.pose_id));
    }
    return absl::OkStatus();
  });
  if (!status.ok()) return status;
  absl::StatusOr<Stmt> s = impl_->Prepare(absl::StrCat(
      "SELECT ", kCaptureColumns, " FROM captures WHERE session_id = ? AND pose_id = ?"));
  if (!s.ok()) return s.status();
  s->Bind(1, update.session_id).Bind(2, update.pose_id);
  absl::StatusOr<bool> row = s->Step();
  if (!row.ok()) return row.status();
  if (!*row) return absl::NotFoundError("capture vanished");
  return ReadCapture(*s);
}

// --- Jobs --------------------------------------------------------------------------

absl::StatusOr<JobRecord> Store::CreateJob(const JobRecord& job) {
  absl::MutexLock lock(&impl_->mu);
  JobRecord out = job;
  absl::Status status = impl_->Write([&]() -> absl::Status {
    absl::StatusOr<bool> exists = impl_->SessionExists(job.session_id);
    if (!exists.ok()) return exists.status();
    if (!*exists) {
      return absl::NotFoundError(absl::StrCat("session '", job.session_id, "' not found"));
    }
    absl::StatusOr<Stmt> n = impl_->Prepare(
        "SELECT COALESCE((SELECT seq FROM sqlite_sequence WHERE name = 'jobs'), 0) + 1");
    if (!n.ok()) return n.status();
    if (absl::StatusOr<bool> row = n->Step(); !row.ok()) return row.status();
    const int64_t seq = n->Int(0);
    out.job_id = absl::StrFormat("j-%06d", seq);
    out.state = JobState::kQueued;
    out.create_time_ms = NowMs();
    out.attempt = 0;
    out.start_time_ms = out.end_time_ms = 0;
    out.error_code = 0;
    out.error_message.clear();
    out.cancel_requested = false;
    absl::StatusOr<Stmt> s = impl_->Prepare(
        "INSERT INTO jobs(seq, job_id, session_id, display_name, state, request_data, "
        "stage, capture_count, max_iterations, create_time_ms) "
        "VALUES(?, ?, ?, ?, ?, ?, ?, ?, ?, ?)");
    if (!s.ok()) return s.status();
    s->Bind(1, seq).Bind(2, out.job_id).Bind(3, out.session_id).Bind(4, out.display_name);
    s->Bind(5, static_cast<int>(out.state)).BindBlob(6, out.request_data).Bind(7, out.stage);
    s->Bind(8, out.capture_count).Bind(9, out.max_iterations).Bind(10, out.create_time_ms);
    return s->Run();
  });
  if (!status.ok()) return status;
  return out;
}

absl::StatusOr<JobRecord> Store::GetJob(const std::string& job_id) {
  absl::MutexLock lock(&impl_->mu);
  return impl_->LoadJob(job_id);
}

absl::StatusOr<Page<JobRecord>> Store::ListJobs(const std::string& session_id, int page_size,
                                                const std::string& page_token) {
  if (absl::Status s = CheckPageSize(page_size); !s.ok()) return s;
  int64_t before = std::numeric_limits<int64_t>::max();
  if (!page_token.empty()) {
    absl::StatusOr<int64_t> t = ParseToken(page_token);
    if (!t.ok()) return t.status();
    before = *t;
  }
  absl::MutexLock lock(&impl_->mu);
  if (!session_id.empty()) {
    absl::StatusOr<bool> exists = impl_->SessionExists(session_id);
    if (!exists.ok()) return exists.status();
    if (!*exists) {
      return absl::NotFoundError(absl::StrCat("session '", session_id, "' not found"));
    }
  }
  absl::StatusOr<Stmt> s = impl_->Prepare(absl::StrCat(
      "SELECT ", kJobColumns, " FROM jobs WHERE seq < ? AND (? = '' OR session_id = ?) ",
      "ORDER BY seq DESC LIMIT ?"));
  if (!s.ok()) return s.status();
  s->Bind(1, before).Bind(2, session_id).Bind(3, session_id).Bind(4, page_size + 1);
  return ReadSeqPage<JobRecord>(*s, page_size, ReadJob);
}

absl::StatusOr<std::vector<JobRecord>> Store::ListJobsInState(const std::vector<JobState>& states) {
  std::vector<std::string> nums;
  for (JobState st : states) nums.push_back(absl::StrCat(static_cast<int>(st)));
  if (nums.empty()) return std::vector<JobRecord>{};
  absl::MutexLock lock(&impl_->mu);
  absl::StatusOr<Stmt> s =
      impl_->Prepare(absl::StrCat("SELECT ", kJobColumns, " FROM jobs WHERE state IN (",
                                  absl::StrJoin(nums, ","), ") ORDER BY seq"));
  if (!s.ok()) return s.status();
  std::vector<JobRecord> out;
  while (true) {
    absl::StatusOr<bool> row = s->Step();
    if (!row.ok()) return row.status();
    if (!*row) break;
    out.push_back(ReadJob(*s));
  }
  return out;
}

absl::StatusOr<JobRecord> Store::StartJob(const std::string& job_id) {
  absl::MutexLock lock(&impl_->mu);
  absl::Status status = impl_->Write([&]() -> absl::Status {
    absl::StatusOr<JobRecord> job = impl_->LoadJob(job_id);
    if (!job.ok()) return job.status();
    if (job->state != JobState::kQueued) {
      return absl::FailedPreconditionError(
          absl::StrCat("job '", job_id, "' is ", JobStateName(job->state), ", not QUEUED"));
    }
    absl::StatusOr<Stmt> s = impl_->Prepare(
        "UPDATE jobs SET state = 2, start_time_ms = ?, attempt = attempt + 1, "
        "iteration = 0, rms_mm = 0, stage = 'starting' WHERE job_id = ?");
    if (!s.ok()) return s.status();
    s->Bind(1, NowMs()).Bind(2, job_id);
    return s->Run();
  });
  if (!status.ok()) return status;
  return impl_->LoadJob(job_id);
}

absl::Status Store::UpdateJobProgress(const std::string& job_id, int iteration, int max_iterations,
                                      double rms_mm, const std::string& stage) {
  absl::MutexLock lock(&impl_->mu);
  return impl_->Write([&]() -> absl::Status {
    absl::StatusOr<Stmt> s = impl_->Prepare(
        "UPDATE jobs SET iteration = ?, max_iterations = ?, rms_mm = ?, stage = ? "
        "WHERE job_id = ? AND state = 2");
    if (!s.ok()) return s.status();
    s->Bind(1, iteration).Bind(2, max_iterations).Bind(3, rms_mm).Bind(4, stage);
    s->Bind(5, job_id);
    return s->Run();
  });
}

absl::StatusOr<JobRecord> Store::RequestCancel(const std::string& job_id) {
  absl::MutexLock lock(&impl_->mu);
  absl::Status status = impl_->Write([&]() -> absl::Status {
    absl::StatusOr<JobRecord> job = impl_->LoadJob(job_id);
    if (!job.ok()) return job.status();
    if (IsTerminal(job->state)) return absl::OkStatus();
    absl::StatusOr<Stmt> s =
        impl_->Prepare(job->state == JobState::kQueued
                           ? "UPDATE jobs SET cancel_requested = 1, state = 5, end_time_ms = ?, "
                             "error_code = 1, error_message = 'cancelled before it started', "
                             "stage = 'cancelled' WHERE job_id = ?"
                           : "UPDATE jobs SET cancel_requested = 1 WHERE job_id = ?");
    if (!s.ok()) return s.status();
    if (job->state == JobState::kQueued) {
      s->Bind(1, NowMs()).Bind(2, job_id);
    } else {
      s->Bind(1, job_id);
    }
    return s->Run();
  });
  if (!status.ok()) return status;
  return impl_->LoadJob(job_id);
}

absl::StatusOr<JobRecord> Store::FinishJob(const std::string& job_id, JobState state,
                                           const absl::Status& error,
                                           const std::optional<ResultRecord>& result) {
  if (!IsTerminal(state)) {
    return absl::InvalidArgumentError(
        absl::StrCat("FinishJob: state ", JobStateName(state), " is not terminal"));
  }
  if (state == JobState::kSucceeded && !result.has_value()) {
    return absl::InvalidArgumentError("FinishJob: SUCCEEDED needs a result");
  }
  if (state != JobState::kSucceeded && error.ok()) {
    return absl::InvalidArgumentError("FinishJob: FAILED/CANCELLED needs an error status");
  }
  absl::MutexLock lock(&impl_->mu);
  absl::Status status = impl_->Write([&]() -> absl::Status {
    absl::StatusOr<JobRecord> job = impl_->LoadJob(job_id);
    if (!job.ok()) return job.status();
    if (IsTerminal(job->state)) {
      return absl::FailedPreconditionError(
          absl::StrCat("job '", job_id, "' is already ", JobStateName(job->state)));
    }
    absl::StatusOr<Stmt> s = impl_->Prepare(
        "UPDATE jobs SET state = ?, error_code = ?, error_message = ?, end_time_ms = ?, "
        "stage = ? WHERE job_id = ?");
    if (!s.ok()) return s.status();
    s->Bind(1, static_cast<int>(state)).Bind(2, static_cast<int>(error.code()));
    s->Bind(3, std::string(error.message())).Bind(4, NowMs());
    s->Bind(5, std::string(state == JobState::kSucceeded ? "done" : "ended"));
    s->Bind(6, job_id);
    if (absl::Status e = s->Run(); !e.ok()) return e;
    if (result.has_value()) {
      absl::StatusOr<Stmt> r = impl_->Prepare(
          "INSERT OR REPLACE INTO results(job_id, result_data, result_json) VALUES(?, ?, ?)");
      if (!r.ok()) return r.status();
      r->Bind(1, job_id).BindBlob(2, result->result_data).Bind(3, result->result_json);
      if (absl::Status e = r->Run(); !e.ok()) return e;
    }
    return absl::OkStatus();
  });
  if (!status.ok()) return status;
  return impl_->LoadJob(job_id);
}

absl::Status Store::RequeueJob(const std::string& job_id, const std::string& stage) {
  absl::MutexLock lock(&impl_->mu);
  return impl_->Write([&]() -> absl::Status {
    absl::StatusOr<JobRecord> job = impl_->LoadJob(job_id);
    if (!job.ok()) return job.status();
    if (job->state != JobState::kRunning) {
      return absl::FailedPreconditionError(
          absl::StrCat("job '", job_id, "' is ", JobStateName(job->state), ", not RUNNING"));
    }
    absl::StatusOr<Stmt> s = impl_->Prepare(
        "UPDATE jobs SET state = 1, iteration = 0, rms_mm = 0, stage = ? WHERE job_id = ?");
    if (!s.ok()) return s.status();
    s->Bind(1, stage).Bind(2, job_id);
    return s->Run();
  });
}

absl::StatusOr<ResultRecord> Store::GetResult(const std::string& job_id) {
  absl::MutexLock lock(&impl_->mu);
  absl::StatusOr<Stmt> s =
      impl_->Prepare("SELECT job_id, result_data, result_json FROM results WHERE job_id = ?");
  if (!s.ok()) return s.status();
  s->Bind(1, job_id);
  absl::StatusOr<bool> row = s->Step();
  if (!row.ok()) return row.status();
  if (!*row) return absl::NotFoundError(absl::StrCat("job '", job_id, "' has no result"));
  return ResultRecord{s->Text(0), s->Blob(1), s->Text(2)};
}

}  // namespace calib::storage
