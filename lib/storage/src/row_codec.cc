#include "row_codec.h"

#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_split.h"
#include "absl/strings/string_view.h"
#include "calib/base/status_macros.h"
#include "calib/storage/records.h"
#include "sqlite_util.h"

namespace calib::storage {
namespace {

// Joint angles as exact decimal text: "%.17g" round-trips every double.
void BindJoints(Stmt& s, int i, const CaptureRecord& r) {
  s.Bind(i, absl::StrJoin(r.joints_deg, ",", [](std::string* out, double v) {
           absl::StrAppend(out, absl::StrFormat("%.17g", v));
         }));
}

absl::Status ReadJoints(const Stmt& s, int c, CaptureRecord& r) {
  const std::string text = s.Text(c);
  r.joints_deg.clear();
  if (text.empty()) return absl::OkStatus();
  for (absl::string_view part : absl::StrSplit(text, ',')) {
    double v = 0;
    if (!absl::SimpleAtod(part, &v)) {
      return absl::DataLossError(absl::StrCat("storage: corrupt joint list '", text, "'"));
    }
    r.joints_deg.push_back(v);
  }
  return absl::OkStatus();
}

// One coordinate of the apex.
template <int kAxis>
constexpr Column<CaptureRecord> ApexAxis(const char* name) {
  return {name,
          [](const Stmt& s, int c, CaptureRecord& r) {
            r.apex_mm[kAxis] = s.Double(c);
            return absl::OkStatus();
          },
          [](Stmt& s, int i, const CaptureRecord& r) { s.Bind(i, r.apex_mm[kAxis]); }};
}

constexpr Column<RobotRecord> kRobotColumns[] = {
    Field<&RobotRecord::name>("name"),
    Field<&RobotRecord::model_text>("model_text"),
    Field<&RobotRecord::description>("description"),
    Field<&RobotRecord::create_time_ms>("create_time_ms"),
};

constexpr Column<SessionRecord> kSessionColumns[] = {
    Field<&SessionRecord::session_id>("session_id"),
    Field<&SessionRecord::display_name>("display_name"),
    Field<&SessionRecord::robot_model>("robot_model"),
    Field<&SessionRecord::joint_count>("joint_count"),
    Field<&SessionRecord::jig_leg_length_mm>("jig_leg_length_mm"),
    Field<&SessionRecord::create_time_ms>("create_time_ms"),
};

constexpr Column<CaptureRecord> kCaptureColumns[] = {
    Field<&CaptureRecord::session_id>("session_id"),
    Field<&CaptureRecord::pose_id>("pose_id"),
    {"joints_deg", ReadJoints, BindJoints},
    Field<&CaptureRecord::source>("source"),
    Field<&CaptureRecord::state>("state"),
    Field<&CaptureRecord::rejection_reason>("rejection_reason"),
    ApexAxis<0>("apex_x_mm"),
    ApexAxis<1>("apex_y_mm"),
    ApexAxis<2>("apex_z_mm"),
    BlobField<&CaptureRecord::feature_data>("feature_data"),
    Field<&CaptureRecord::point_count>("point_count"),
    Field<&CaptureRecord::create_time_ms>("create_time_ms"),
};

constexpr Column<JobRecord> kJobColumns[] = {
    Field<&JobRecord::job_id>("job_id"),
    Field<&JobRecord::session_id>("session_id"),
    Field<&JobRecord::display_name>("display_name"),
    Field<&JobRecord::state>("state"),
    BlobField<&JobRecord::request_data>("request_data"),
    Field<&JobRecord::error_code>("error_code"),
    Field<&JobRecord::error_message>("error_message"),
    Field<&JobRecord::iteration>("iteration"),
    Field<&JobRecord::max_iterations>("max_iterations"),
    Field<&JobRecord::rms_mm>("rms_mm"),
    Field<&JobRecord::stage>("stage"),
    Field<&JobRecord::attempt>("attempt"),
    Field<&JobRecord::capture_count>("capture_count"),
    Field<&JobRecord::create_time_ms>("create_time_ms"),
    Field<&JobRecord::start_time_ms>("start_time_ms"),
    Field<&JobRecord::end_time_ms>("end_time_ms"),
    Field<&JobRecord::cancel_requested>("cancel_requested"),
};

constexpr Column<ResultRecord> kResultColumns[] = {
    Field<&ResultRecord::job_id>("job_id"),
    BlobField<&ResultRecord::result_data>("result_data"),
};

}  // namespace

const Table<RobotRecord> kRobotTable{"robots", kRobotColumns};
const Table<SessionRecord> kSessionTable{"sessions", kSessionColumns};
const Table<CaptureRecord> kCaptureTable{"captures", kCaptureColumns};
const Table<JobRecord> kJobTable{"jobs", kJobColumns};
const Table<ResultRecord> kResultTable{"results", kResultColumns};

std::string SessionSelect() {
  return absl::StrCat(
      "SELECT s.seq, ", ColumnList(kSessionTable, "s."),
      ", (SELECT COUNT(*) FROM captures c WHERE c.session_id = s.session_id), "
      "(SELECT COUNT(*) FROM captures c WHERE c.session_id = s.session_id AND c.state = 1) "
      "FROM sessions s");
}

absl::StatusOr<SessionRecord> ReadSessionRow(const Stmt& s) {
  ASSIGN_OR_RETURN(SessionRecord r, ReadRow(s, kSessionTable, /*first_column=*/1));
  const int counts = 1 + static_cast<int>(kSessionTable.columns.size());
  r.capture_count = static_cast<int>(s.Int(counts));
  r.accepted_capture_count = static_cast<int>(s.Int(counts + 1));
  return r;
}

std::string JobSelect() {
  return absl::StrCat("SELECT seq, ", ColumnList(kJobTable), " FROM jobs");
}

absl::StatusOr<JobRecord> ReadJobRow(const Stmt& s) {
  return ReadRow(s, kJobTable, /*first_column=*/1);
}

std::string CaptureSelect() {
  return absl::StrCat("SELECT ", ColumnList(kCaptureTable), " FROM captures");
}

absl::StatusOr<int64_t> PageCursor(int page_size, const std::string& page_token, int64_t first) {
  if (page_size < 1 || page_size > 1000) {
    return absl::InvalidArgumentError(
        absl::StrFormat("page_size %d is not in [1, 1000]", page_size));
  }
  if (page_token.empty()) return first;
  int64_t v = 0;
  if (!absl::SimpleAtoi(page_token, &v) || v < 0) {
    return absl::InvalidArgumentError(absl::StrCat(
        "page_token '", page_token,
        "' is not valid: pass the next_page_token of the previous response unchanged"));
  }
  return v;
}

}  // namespace calib::storage
