#include "sql_connection.h"

#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/string_view.h"
#include "absl/time/clock.h"
#include "calib/base/status_macros.h"

namespace calib::storage {

int64_t NowMs() { return absl::ToUnixMillis(absl::Now()); }

absl::StatusOr<Stmt> Connection::Prepare(absl::string_view sql) {
  if (in_write_ && fail_at_ >= 0 && statement_index_++ == fail_at_) {
    fail_at_ = -1;
    return absl::InternalError(
        absl::StrCat("storage: injected failure before statement: ", sql.substr(0, 40)));
  }
  ASSIGN_OR_RETURN(std::unique_ptr<StmtImpl> impl, PrepareImpl(sql));
  return Stmt(std::move(impl));
}

absl::Status Connection::Write(const std::function<absl::Status()>& body) {
  if (absl::Status s = Exec(BeginSql()); !s.ok()) {
    fail_at_ = -1;
    return s;
  }
  in_write_ = true;
  statement_index_ = 0;
  absl::Status status = body();
  in_write_ = false;
  fail_at_ = -1;
  if (status.ok()) status = Exec("COMMIT");
  if (!status.ok()) Exec("ROLLBACK").IgnoreError();
  return status;
}

}  // namespace calib::storage
