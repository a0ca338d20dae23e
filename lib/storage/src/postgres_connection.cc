#include "postgres_connection.h"

#include <libpq-fe.h>

#include <cstddef>
#include <cstdint>
#include <exception>
#include <memory>
#include <pqxx/pqxx>
#include <string>
#include <utility>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/string_view.h"
#include "calib/base/status_macros.h"
#include "sql_connection.h"

namespace calib::storage {

struct PostgresConnection::State {
  std::unique_ptr<pqxx::connection> conn;
  std::string connect_url;  // as given (never in a message)
  std::string url;          // redacted, for messages
  int lock_timeout_ms = 0;
  bool in_write = false;
  int changes = 0;
};

namespace {

std::string Trimmed(const char* what) {
  return std::string(absl::StripTrailingAsciiWhitespace(what));
}

// The status of a failed statement: by SQLSTATE class (data exceptions are the caller's
// values; a lock timeout, a serialization failure or a deadlock is worth a retry).
absl::Status SqlStateError(const std::string& sqlstate, absl::string_view what,
                           const std::string& message) {
  if (sqlstate == "55P03" || sqlstate == "40001" || sqlstate == "40P01") {
    return absl::UnavailableError(
        absl::StrCat("storage: ", what, ": the database is busy (", message, "): retry"));
  }
  if (absl::StartsWith(sqlstate, "08")) {
    return absl::UnavailableError(absl::StrCat("storage: ", what, ": ", message));
  }
  if (absl::StartsWith(sqlstate, "22")) {
    return absl::InvalidArgumentError(
        absl::StrCat("storage: ", what, ": PostgreSQL refused a value: ", message));
  }
  return absl::InternalError(
      absl::StrCat("storage: ", what, ": ", message, " (SQLSTATE ", sqlstate, ")"));
}

// Runs `f` (libpqxx calls) and turns what it throws into a status.
template <typename F>
absl::Status Guard(const PostgresConnection::State& state, absl::string_view what, F f) {
  try {
    f();
    return absl::OkStatus();
  } catch (const pqxx::broken_connection& e) {
    return absl::UnavailableError(
        absl::StrCat("storage: ", what, ": the connection to PostgreSQL at '", state.url,
                     "' is lost: ", Trimmed(e.what()), " (calibd reconnects at the next call)"));
  } catch (const pqxx::sql_error& e) {
    return SqlStateError(e.sqlstate(), what, Trimmed(e.what()));
  } catch (const std::exception& e) {
    return absl::InternalError(absl::StrCat("storage: ", what, ": ", Trimmed(e.what())));
  }
}

// (Re)opens state.conn with the session settings. Unavailable when the server cannot be
// reached or refuses the login.
absl::Status Connect(PostgresConnection::State& state) {
  try {
    state.conn = std::make_unique<pqxx::connection>(state.connect_url);
  } catch (const std::exception& e) {
    return absl::UnavailableError(absl::StrCat(
        "storage: cannot connect to PostgreSQL at '", state.url, "': ", Trimmed(e.what()),
        " (check the URL, that the server is up and that it accepts this user)"));
  }
  return Guard(state, "connection settings", [&] {
    state.conn->set_variable("lock_timeout", absl::StrCat(state.lock_timeout_ms));
    state.conn->set_variable("client_min_messages", "warning");
  });
}

// Runs `f` on the connection. Outside a write (`may_reconnect`) a lost connection is
// reopened, before `f` or once after `f` met it; inside a write it fails the write.
template <typename F>
absl::Status Call(PostgresConnection::State& state, absl::string_view what, bool may_reconnect,
                  F f) {
  if (!state.conn->is_open()) {
    if (!may_reconnect) {
      return absl::UnavailableError(
          absl::StrCat("storage: the connection to PostgreSQL at '", state.url,
                       "' was lost during a write; nothing of it was stored: retry"));
    }
    RETURN_IF_ERROR(Connect(state));
  }
  absl::Status s = Guard(state, what, f);
  if (s.code() == absl::StatusCode::kUnavailable && may_reconnect && !state.conn->is_open()) {
    RETURN_IF_ERROR(Connect(state));
    s = Guard(state, what, f);
  }
  return s;
}

// `sql` with its `?` placeholders (outside string literals) numbered $1, $2, ...
std::string NumberPlaceholders(absl::string_view sql) {
  std::string out;
  out.reserve(sql.size() + 16);
  int n = 0;
  bool quoted = false;
  for (const char ch : sql) {
    if (ch == '\'') quoted = !quoted;
    if (ch == '?' && !quoted) {
      absl::StrAppend(&out, "$", ++n);
    } else {
      out.push_back(ch);
    }
  }
  return out;
}

// bytea input in hex format: "\x" and two hex digits a byte.
std::string ByteaHex(const std::string& bytes) {
  static constexpr char kDigits[] = "0123456789abcdef";
  std::string out(2 + 2 * bytes.size(), '\0');
  out[0] = '\\';
  out[1] = 'x';
  for (std::size_t i = 0; i < bytes.size(); ++i) {
    const auto b = static_cast<unsigned char>(bytes[i]);
    out[2 + 2 * i] = kDigits[b >> 4];
    out[3 + 2 * i] = kDigits[b & 15];
  }
  return out;
}

class PostgresStmt final : public StmtImpl {
 public:
  PostgresStmt(PostgresConnection::State* state, absl::string_view sql)
      : state_(state), sql_(NumberPlaceholders(sql)) {}

  void BindInt(int i, int64_t v) override { Set(i, absl::StrCat(v)); }
  // %.17g round-trips every double; PostgreSQL reads inf and nan too.
  void BindDouble(int i, double v) override { Set(i, absl::StrFormat("%.17g", v)); }
  void BindText(int i, const std::string& v) override {
    if (v.find('\0') != std::string::npos && bind_error_.ok()) {
      bind_error_ = absl::InvalidArgumentError(absl::StrFormat(
          "storage: text parameter %d holds a NUL byte, which PostgreSQL cannot store: "
          "remove it",
          i));
    }
    Set(i, v);
  }
  void BindBlob(int i, const std::string& v) override { Set(i, ByteaHex(v)); }
  // A large blob (a scan) as the statement's last parameter goes in binary format: half
  // the bytes of hex text and no hex decoding on the server (bench/upload_bench, a 10 MB
  // scan: store write ~172 -> ~95 ms). Anywhere else it is sent as hex text.
  void BindBlobNoCopy(int i, const std::string& v) override {
    Set(i, v);
    binary_param_ = i;
  }

  absl::StatusOr<bool> Step() override {
    if (!bind_error_.ok()) return bind_error_;
    if (!executed_) {
      executed_ = true;
      RETURN_IF_ERROR(Call(*state_, "statement", !state_->in_write, [&] {
        pqxx::nontransaction tx(*state_->conn);
        if (binary_param_ > 0 && static_cast<std::size_t>(binary_param_) == params_.size()) {
          const pqxx::binarystring blob(params_.back().data(), params_.back().size());
          result_ = tx.exec_params(
              sql_, pqxx::prepare::make_dynamic_params(params_.begin(), params_.end() - 1), blob);
        } else {
          if (binary_param_ > 0) {
            params_[static_cast<std::size_t>(binary_param_) - 1] =
                ByteaHex(params_[static_cast<std::size_t>(binary_param_) - 1]);
          }
          result_ = tx.exec_params(sql_, pqxx::prepare::make_dynamic_params(params_));
        }
      }));
      state_->changes = static_cast<int>(result_.affected_rows());
      row_ = 0;
    } else {
      ++row_;
    }
    return row_ < result_.size();
  }

  int64_t Int(int c) const override {
    int64_t v = 0;
    return absl::SimpleAtoi(Field(c), &v) ? v : 0;
  }
  double Double(int c) const override {
    double v = 0;
    return absl::SimpleAtod(Field(c), &v) ? v : 0;
  }
  std::string Text(int c) const override { return std::string(Field(c)); }
  std::string Blob(int c) const override {
    const pqxx::field f = result_[static_cast<pqxx::result::size_type>(row_)][c];
    return f.is_null() ? std::string() : pqxx::binarystring(f).str();
  }

 private:
  void Set(int i, std::string v) {
    if (i < 1) return;
    if (params_.size() < static_cast<std::size_t>(i)) params_.resize(i);
    params_[i - 1] = std::move(v);
  }
  absl::string_view Field(int c) const {
    const pqxx::field f = result_[static_cast<pqxx::result::size_type>(row_)][c];
    return f.is_null() ? absl::string_view() : absl::string_view(f.c_str(), f.size());
  }

  PostgresConnection::State* state_;
  const std::string sql_;
  std::vector<std::string> params_;
  int binary_param_ = 0;  // 1-based index of a BindBlobNoCopy parameter, 0: none
  absl::Status bind_error_;
  bool executed_ = false;
  pqxx::result result_;
  std::size_t row_ = 0;
};

}  // namespace

std::string RedactPostgresUrl(absl::string_view url) {
  std::string out(url);
  // postgresql://user:PASSWORD@host
  const std::size_t scheme = out.find("://");
  if (scheme != std::string::npos) {
    const std::size_t at = out.find('@', scheme + 3);
    const std::size_t colon = out.find(':', scheme + 3);
    if (at != std::string::npos && colon != std::string::npos && colon < at) {
      out.replace(colon + 1, at - colon - 1, "***");
    }
  }
  // password=PASSWORD (a key=value string or a URI query parameter)
  for (std::size_t p = out.find("password="); p != std::string::npos;
       p = out.find("password=", p + 1)) {
    const std::size_t begin = p + 9;
    std::size_t end = out.find_first_of(" &", begin);
    if (end == std::string::npos) end = out.size();
    out.replace(begin, end - begin, "***");
  }
  return out;
}

PostgresConnection::PostgresConnection(std::unique_ptr<State> state) : state_(std::move(state)) {}
PostgresConnection::~PostgresConnection() = default;

absl::StatusOr<std::unique_ptr<PostgresConnection>> PostgresConnection::Open(const std::string& url,
                                                                             int lock_timeout_ms) {
  auto state = std::make_unique<State>();
  state->connect_url = url;
  state->url = RedactPostgresUrl(url);
  state->lock_timeout_ms = lock_timeout_ms;
  char* parse_error = nullptr;
  PQconninfoOption* parsed = PQconninfoParse(url.c_str(), &parse_error);
  if (parsed == nullptr) {
    absl::Status s = absl::InvalidArgumentError(absl::StrCat(
        "database URL '", state->url,
        "' is not valid: ", parse_error != nullptr ? Trimmed(parse_error) : "out of memory",
        " (expected postgresql://USER@HOST:PORT/DATABASE)"));
    PQfreemem(parse_error);
    return s;
  }
  PQconninfoFree(parsed);
  RETURN_IF_ERROR(Connect(*state));
  return std::unique_ptr<PostgresConnection>(new PostgresConnection(std::move(state)));
}

absl::StatusOr<std::unique_ptr<StmtImpl>> PostgresConnection::PrepareImpl(absl::string_view sql) {
  return std::make_unique<PostgresStmt>(state_.get(), sql);
}

absl::Status PostgresConnection::Exec(const std::string& sql) {
  // Write() brackets its body with BeginSql() and COMMIT or ROLLBACK.
  const bool begin = sql == BeginSql();
  const bool end = sql == "COMMIT" || sql == "ROLLBACK";
  // Inside a write, and for its COMMIT, a lost connection is never reopened: a statement
  // or COMMIT on a new connection would run outside the write (and "succeed" with nothing
  // or only part of it stored). A ROLLBACK has nothing to undo on a new connection.
  const bool may_reconnect = !state_->in_write && sql != "COMMIT";
  if (end) state_->in_write = false;
  if (sql == "ROLLBACK" && !state_->conn->is_open()) return absl::OkStatus();
  RETURN_IF_ERROR(Call(*state_, sql.size() < 40 ? sql : sql.substr(0, 40), may_reconnect, [&] {
    pqxx::nontransaction tx(*state_->conn);
    tx.exec(sql);
  }));
  if (begin) state_->in_write = true;
  return absl::OkStatus();
}

int PostgresConnection::Changes() const { return state_->changes; }

}  // namespace calib::storage
