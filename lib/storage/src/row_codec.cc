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
#include "sql_connection.h"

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

// The column of each field is named after it.
#define CALIB_COLUMN(R, member) Field<&R::member>(#member)
#define CALIB_BLOB_COLUMN(R, member) BlobField<&R::member>(#member)

// robots: custom models, keyed by name.
constexpr Column<RobotRecord> kRobotColumns[] = {
    CALIB_COLUMN(RobotRecord, name),
    CALIB_COLUMN(RobotRecord, model_text),
    CALIB_COLUMN(RobotRecord, description),
    CALIB_COLUMN(RobotRecord, create_time_ms),
};

// sessions (plus seq: their order and page token).
constexpr Column<SessionRecord> kSessionColumns[] = {
    CALIB_COLUMN(SessionRecord, session_id),        CALIB_COLUMN(SessionRecord, display_name),
    CALIB_COLUMN(SessionRecord, robot_model),       CALIB_COLUMN(SessionRecord, joint_count),
    CALIB_COLUMN(SessionRecord, jig_leg_length_mm), CALIB_COLUMN(SessionRecord, create_time_ms),
};

// captures, keyed by (session_id, pose_id).
constexpr Column<CaptureRecord> kCaptureColumns[] = {
    CALIB_COLUMN(CaptureRecord, session_id),
    CALIB_COLUMN(CaptureRecord, pose_id),
    {"joints_deg", ReadJoints, BindJoints},
    CALIB_COLUMN(CaptureRecord, source),
    CALIB_COLUMN(CaptureRecord, state),
    CALIB_COLUMN(CaptureRecord, rejection_reason),
    ApexAxis<0>("apex_x_mm"),
    ApexAxis<1>("apex_y_mm"),
    ApexAxis<2>("apex_z_mm"),
    CALIB_BLOB_COLUMN(CaptureRecord, feature_data),
    CALIB_COLUMN(CaptureRecord, point_count),
    CALIB_COLUMN(CaptureRecord, create_time_ms),
};

// jobs (plus seq: their order and page token).
constexpr Column<JobRecord> kJobColumns[] = {
    CALIB_COLUMN(JobRecord, job_id),
    CALIB_COLUMN(JobRecord, session_id),
    CALIB_COLUMN(JobRecord, display_name),
    CALIB_COLUMN(JobRecord, state),
    CALIB_BLOB_COLUMN(JobRecord, request_data),
    CALIB_COLUMN(JobRecord, error_code),
    CALIB_COLUMN(JobRecord, error_message),
    CALIB_COLUMN(JobRecord, iteration),
    CALIB_COLUMN(JobRecord, max_iterations),
    CALIB_COLUMN(JobRecord, rms_mm),
    CALIB_COLUMN(JobRecord, stage),
    CALIB_COLUMN(JobRecord, attempt),
    CALIB_COLUMN(JobRecord, capture_count),
    CALIB_COLUMN(JobRecord, create_time_ms),
    CALIB_COLUMN(JobRecord, start_time_ms),
    CALIB_COLUMN(JobRecord, end_time_ms),
    CALIB_COLUMN(JobRecord, cancel_requested),
};

// results, keyed by job_id (one copy: the serialized result).
constexpr Column<ResultRecord> kResultColumns[] = {
    CALIB_COLUMN(ResultRecord, job_id),
    CALIB_BLOB_COLUMN(ResultRecord, result_data),
};

#undef CALIB_COLUMN
#undef CALIB_BLOB_COLUMN

}  // namespace

const Table<RobotRecord> kRobotTable{"robots", kRobotColumns};
const Table<SessionRecord> kSessionTable{"sessions", kSessionColumns};
const Table<CaptureRecord> kCaptureTable{"captures", kCaptureColumns};
const Table<JobRecord> kJobTable{"jobs", kJobColumns};
const Table<ResultRecord> kResultTable{"results", kResultColumns};

std::string SessionSelect(int schema_version) {
  return absl::StrCat(
      "SELECT s.seq, ", ColumnList(kSessionTable, "s."),
      ", (SELECT COUNT(*) FROM captures c WHERE c.session_id = s.session_id), "
      "(SELECT COUNT(*) FROM captures c WHERE c.session_id = s.session_id AND c.state = 1), ",
      schema_version >= 4 ? "s.owner" : "''", " FROM sessions s");
}

absl::StatusOr<SessionRecord> ReadSessionRow(const Stmt& s) {
  ASSIGN_OR_RETURN(SessionRecord r, ReadRow(s, kSessionTable, /*first_column=*/1));
  const int counts = 1 + static_cast<int>(kSessionTable.columns.size());
  r.capture_count = static_cast<int>(s.Int(counts));
  r.accepted_capture_count = static_cast<int>(s.Int(counts + 1));
  r.owner = s.Text(counts + 2);
  return r;
}

std::string JobSelect() {
  return absl::StrCat("SELECT seq, ", ColumnList(kJobTable), " FROM jobs");
}

absl::StatusOr<JobRecord> ReadJobRow(const Stmt& s) {
  return ReadRow(s, kJobTable, /*first_column=*/1);
}

std::string CaptureSelect(int schema_version) {
  return absl::StrCat("SELECT ", ColumnList(kCaptureTable), ", ",
                      schema_version >= kMarkersSchemaVersion ? "markers" : "''", " FROM captures");
}

std::string MarkersText(const std::vector<MarkerPointRecord>& markers) {
  return absl::StrJoin(markers, ";", [](std::string* out, const MarkerPointRecord& m) {
    absl::StrAppend(
        out, m.marker, ":",
        absl::StrFormat("%.17g,%.17g,%.17g", m.position_mm[0], m.position_mm[1], m.position_mm[2]));
  });
}

absl::StatusOr<CaptureRecord> ReadCaptureRow(const Stmt& s) {
  ASSIGN_OR_RETURN(CaptureRecord r, ReadRow(s, kCaptureTable));
  const std::string text = s.Text(static_cast<int>(kCaptureTable.columns.size()));
  if (text.empty()) return r;
  for (absl::string_view item : absl::StrSplit(text, ';')) {
    const std::vector<absl::string_view> parts = absl::StrSplit(item, absl::ByAnyChar(":,"));
    MarkerPointRecord m;
    bool ok = parts.size() == 4 && absl::SimpleAtoi(parts[0], &m.marker);
    for (int a = 0; ok && a < 3; ++a)
      ok = absl::SimpleAtod(parts[static_cast<size_t>(a + 1)], &m.position_mm[a]);
    if (!ok) return absl::DataLossError(absl::StrCat("storage: corrupt marker list '", text, "'"));
    r.markers.push_back(m);
  }
  return r;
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
