// SqlStore: custom robot models.
#include <mutex>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/str_cat.h"
#include "calib/base/status_macros.h"
#include "calib/storage/records.h"
#include "row_codec.h"
#include "sql_connection.h"
#include "sql_store.h"

namespace calib::storage {
namespace {

std::string RobotSelect() {
  return absl::StrCat("SELECT ", ColumnList(kRobotTable), " FROM robots");
}

absl::StatusOr<RobotRecord> ReadRobot(const Stmt& s) { return ReadRow(s, kRobotTable); }

}  // namespace

absl::Status SqlStore::CreateRobot(const RobotRecord& robot) {
  if (robot.name.empty()) return absl::InvalidArgumentError("robot model name is empty");
  std::lock_guard<std::mutex> lock(mu_);
  return db_->Write([&]() -> absl::Status {
    ASSIGN_OR_RETURN(Stmt q, db_->Prepare("SELECT 1 FROM robots WHERE name = ?"));
    q.Bind(1, robot.name);
    ASSIGN_OR_RETURN(const bool taken, q.Step());
    if (taken) {
      return absl::AlreadyExistsError(
          absl::StrCat("robot model '", robot.name, "' already exists: choose another name"));
    }
    RobotRecord stored = robot;
    if (stored.create_time_ms == 0) stored.create_time_ms = NowMs();
    ASSIGN_OR_RETURN(Stmt s, db_->Prepare(InsertSql(kRobotTable)));
    BindRow(s, kRobotTable, stored);
    return s.Run();
  });
}

absl::StatusOr<RobotRecord> SqlStore::GetRobot(const std::string& name) {
  std::lock_guard<std::mutex> lock(mu_);
  ASSIGN_OR_RETURN(Stmt s, db_->Prepare(absl::StrCat(RobotSelect(), " WHERE name = ?")));
  s.Bind(1, name);
  ASSIGN_OR_RETURN(const bool found, s.Step());
  if (!found) return absl::NotFoundError(absl::StrCat("robot model '", name, "' not found"));
  return ReadRobot(s);
}

absl::StatusOr<std::vector<RobotRecord>> SqlStore::ListRobots() {
  std::lock_guard<std::mutex> lock(mu_);
  ASSIGN_OR_RETURN(Stmt s, db_->Prepare(absl::StrCat(RobotSelect(), " ORDER BY name")));
  return ReadAll<RobotRecord>(s, ReadRobot);
}

}  // namespace calib::storage
