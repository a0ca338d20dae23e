// SqlStore: captures and their raw scans (table scans, compressed with scan_codec.h).
#include <cstdint>
#include <functional>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/string_view.h"
#include "calib/base/status_macros.h"
#include "calib/storage/records.h"
#include "calib/storage/scan_codec.h"
#include "row_codec.h"
#include "sql_connection.h"
#include "sql_store.h"

namespace calib::storage {
namespace {

constexpr char kWherePose[] = " WHERE session_id = ? AND pose_id = ?";

absl::Status NoCaptureError(const std::string& session_id, int pose_id) {
  return absl::NotFoundError(
      absl::StrFormat("session '%s' has no capture at pose_id %d", session_id, pose_id));
}

absl::StatusOr<CaptureRecord> ReadCapture(const Stmt& s) { return ReadCaptureRow(s); }

// Runs `sql` (a statement on one capture, ending in kWherePose) on (session_id, pose_id)
// after `bind` bound the parameters before them; NotFound when it changed no row.
absl::Status ChangeCapture(Connection& db, const std::string& sql, const std::string& session_id,
                           int pose_id, int first_key_param,
                           const std::function<void(Stmt&)>& bind = nullptr) {
  ASSIGN_OR_RETURN(Stmt s, db.Prepare(sql));
  if (bind) bind(s);
  s.Bind(first_key_param, session_id).Bind(first_key_param + 1, pose_id);
  RETURN_IF_ERROR(s.Run());
  if (db.Changes() == 0) return NoCaptureError(session_id, pose_id);
  return absl::OkStatus();
}

}  // namespace

absl::StatusOr<CaptureRecord> SqlStore::LoadCapture(const std::string& session_id, int pose_id) {
  ASSIGN_OR_RETURN(Stmt s, db_->Prepare(absl::StrCat(CaptureSelect(options_.target_schema_version),
                                                     kWherePose)));
  s.Bind(1, session_id).Bind(2, pose_id);
  ASSIGN_OR_RETURN(const bool found, s.Step());
  if (!found) {
    RETURN_IF_ERROR(RequireSession(session_id));
    return NoCaptureError(session_id, pose_id);
  }
  return ReadCapture(s);
}

absl::StatusOr<CaptureRecord> SqlStore::CreateCapture(const CaptureRecord& capture,
                                                      absl::string_view scan_xyz_f32) {
  // Encode outside the lock: it is the slow part.
  EncodedScan scan;
  if (!scan_xyz_f32.empty()) {
    ASSIGN_OR_RETURN(scan, EncodeScan(scan_xyz_f32, options_.scan_compression_level));
  }
  return CreateCapture(capture, scan);
}

absl::StatusOr<CaptureRecord> SqlStore::CreateCapture(const CaptureRecord& capture,
                                                      const EncodedScan& scan) {
  if (capture.pose_id < 0) {
    return absl::InvalidArgumentError(
        absl::StrFormat("pose_id %d is negative: pose ids are >= 0", capture.pose_id));
  }
  if (!scan.empty() && scan.codec != kScanCodecName && scan.codec != kZlibScanCodecName) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "the scan's codec '%s' is unknown (expected %s)", scan.codec, kScanCodecName));
  }
  CaptureRecord out = capture;
  out.create_time_ms = NowMs();
  // The scan's file is written and synced before the lock (scan_files.h): the row that
  // names it commits below, or the file goes again.
  std::string file;
  if (scan_files_ != nullptr && !scan.empty()) {
    ASSIGN_OR_RETURN(file, scan_files_->Write(scan.data));
  }
  std::vector<std::string> replaced_files;
  std::lock_guard<std::mutex> lock(mu_);
  const absl::Status written = db_->Write([&]() -> absl::Status {
    RETURN_IF_ERROR(RequireSession(capture.session_id));
    ASSIGN_OR_RETURN(Stmt q, db_->Prepare(absl::StrCat("SELECT state FROM captures", kWherePose)));
    q.Bind(1, capture.session_id).Bind(2, capture.pose_id);
    ASSIGN_OR_RETURN(const bool exists, q.Step());
    if (exists) {
      if (static_cast<CaptureState>(q.Int(0)) != CaptureState::kRejected) {
        return absl::AlreadyExistsError(
            absl::StrFormat("session '%s' already has an accepted capture at pose_id %d: delete it "
                            "(DeleteCapture) to replace it, or use another pose_id",
                            capture.session_id, capture.pose_id));
      }
      // A rejected capture is replaced; its scan goes with it (ON DELETE CASCADE).
      ASSIGN_OR_RETURN(replaced_files,
                       ScanFilesOf(kWherePose, capture.session_id, capture.pose_id));
      RETURN_IF_ERROR(ChangeCapture(*db_, absl::StrCat("DELETE FROM captures", kWherePose),
                                    capture.session_id, capture.pose_id, 1));
    }
    ASSIGN_OR_RETURN(Stmt s, db_->Prepare(InsertSql(kCaptureTable)));
    BindRow(s, kCaptureTable, out);
    RETURN_IF_ERROR(s.Run());
    if (!out.markers.empty()) {
      if (options_.target_schema_version < kMarkersSchemaVersion) {
        return absl::FailedPreconditionError(absl::StrFormat(
            "this database (schema version %d) cannot store a capture's markers; schema %d "
            "can (open it with the latest schema)",
            options_.target_schema_version, kMarkersSchemaVersion));
      }
      ASSIGN_OR_RETURN(Stmt mk,
                       db_->Prepare(absl::StrCat("UPDATE captures SET markers = ?", kWherePose)));
      mk.Bind(1, MarkersText(out.markers)).Bind(2, out.session_id).Bind(3, out.pose_id);
      RETURN_IF_ERROR(mk.Run());
    }
    if (scan.empty()) return absl::OkStatus();
    if (!file.empty()) {
      ASSIGN_OR_RETURN(Stmt sc,
                       db_->Prepare("INSERT INTO scans(session_id, pose_id, codec, "
                                    "raw_size, data, file_name) VALUES(?, ?, ?, ?, ?, ?)"));
      sc.Bind(1, out.session_id).Bind(2, out.pose_id).Bind(3, scan.codec);
      sc.Bind(4, scan.raw_size).BindBlob(5, std::string()).Bind(6, file);
      return sc.Run();
    }
    ASSIGN_OR_RETURN(Stmt sc, db_->Prepare("INSERT INTO scans(session_id, pose_id, codec, "
                                           "raw_size, data) VALUES(?, ?, ?, ?, ?)"));
    sc.Bind(1, out.session_id).Bind(2, out.pose_id).Bind(3, scan.codec);
    sc.Bind(4, scan.raw_size).BindBlobNoCopy(5, scan.data);
    return sc.Run();
  });
  if (!written.ok()) {
    if (!file.empty()) scan_files_->Remove({file});
    return written;
  }
  if (scan_files_ != nullptr) scan_files_->Remove(replaced_files);
  return out;
}

absl::StatusOr<std::vector<std::string>> SqlStore::ScanFilesOf(const std::string& where,
                                                               const std::string& session_id,
                                                               int pose_id) {
  if (scan_files_ == nullptr) return std::vector<std::string>{};
  ASSIGN_OR_RETURN(Stmt s, db_->Prepare(absl::StrCat("SELECT file_name FROM scans", where,
                                                     " AND file_name IS NOT NULL")));
  s.Bind(1, session_id);
  if (pose_id >= 0) s.Bind(2, pose_id);
  return ReadAll<std::string>(s, FirstText);
}

absl::StatusOr<CaptureRecord> SqlStore::GetCapture(const std::string& session_id, int pose_id) {
  std::lock_guard<std::mutex> lock(mu_);
  return LoadCapture(session_id, pose_id);
}

absl::StatusOr<Page<CaptureRecord>> SqlStore::ListCaptures(const std::string& session_id,
                                                           int page_size,
                                                           const std::string& page_token) {
  ASSIGN_OR_RETURN(const int64_t after, PageCursor(page_size, page_token, -1));
  std::lock_guard<std::mutex> lock(mu_);
  RETURN_IF_ERROR(RequireSession(session_id));
  ASSIGN_OR_RETURN(Stmt s, db_->Prepare(absl::StrCat(
                               CaptureSelect(options_.target_schema_version),
                               " WHERE session_id = ? AND pose_id > ? ORDER BY pose_id LIMIT ?")));
  s.Bind(1, session_id).Bind(2, after).Bind(3, page_size + 1);
  return ReadPage<CaptureRecord>(s, page_size, /*key_column=*/1, ReadCapture);
}

absl::StatusOr<std::vector<CaptureRecord>> SqlStore::ListAcceptedCaptures(
    const std::string& session_id) {
  std::lock_guard<std::mutex> lock(mu_);
  RETURN_IF_ERROR(RequireSession(session_id));
  ASSIGN_OR_RETURN(
      Stmt s, db_->Prepare(absl::StrCat(CaptureSelect(options_.target_schema_version),
                                        " WHERE session_id = ? AND state = 1 ORDER BY pose_id")));
  s.Bind(1, session_id);
  return ReadAll<CaptureRecord>(s, ReadCapture);
}

absl::StatusOr<std::string> SqlStore::GetCaptureScan(const std::string& session_id, int pose_id) {
  EncodedScan scan;
  std::string file;
  {
    std::lock_guard<std::mutex> lock(mu_);
    ASSIGN_OR_RETURN(
        Stmt s, db_->Prepare(absl::StrCat(options_.target_schema_version >= kScanFilesSchemaVersion
                                              ? "SELECT codec, raw_size, data, file_name FROM scans"
                                              : "SELECT codec, raw_size, data, NULL FROM scans",
                                          kWherePose)));
    s.Bind(1, session_id).Bind(2, pose_id);
    ASSIGN_OR_RETURN(const bool found, s.Step());
    if (!found) {
      return absl::NotFoundError(absl::StrFormat(
          "session '%s' has no stored scan at pose_id %d (no such capture, or it was "
          "added from a measured apex)",
          session_id, pose_id));
    }
    scan.codec = s.Text(0);
    scan.raw_size = s.Int(1);
    scan.data = s.Blob(2);
    file = s.Text(3);
  }
  // Read and decode outside the lock.
  if (!file.empty()) {
    if (scan_files_ == nullptr) {
      return absl::DataLossError(absl::StrFormat(
          "the scan of session '%s' pose_id %d is in the file '%s', and this store has no "
          "scan folder (a SQLite database copied to another engine, or opened as :memory:?)",
          session_id, pose_id, file));
    }
    ASSIGN_OR_RETURN(scan.data, scan_files_->Read(file));
  }
  return DecodeScan(scan);
}

absl::Status SqlStore::DeleteCapture(const std::string& session_id, int pose_id) {
  std::vector<std::string> files;
  std::lock_guard<std::mutex> lock(mu_);
  RETURN_IF_ERROR(db_->Write([&]() -> absl::Status {
    ASSIGN_OR_RETURN(files, ScanFilesOf(kWherePose, session_id, pose_id));
    return ChangeCapture(*db_, absl::StrCat("DELETE FROM captures", kWherePose), session_id,
                         pose_id, 1);
  }));
  if (scan_files_ != nullptr) scan_files_->Remove(files);
  return absl::OkStatus();
}

absl::StatusOr<CaptureRecord> SqlStore::UpdateCaptureFeature(const CaptureRecord& update) {
  std::lock_guard<std::mutex> lock(mu_);
  const absl::Status written = db_->Write([&]() -> absl::Status {
    return ChangeCapture(
        *db_,
        absl::StrCat("UPDATE captures SET state = ?, rejection_reason = ?, apex_x_mm = ?, "
                     "apex_y_mm = ?, apex_z_mm = ?, feature_data = ?",
                     kWherePose),
        update.session_id, update.pose_id, 7, [&](Stmt& s) {
          s.Bind(1, static_cast<int>(update.state)).Bind(2, update.rejection_reason);
          s.Bind(3, update.apex_mm[0]).Bind(4, update.apex_mm[1]).Bind(5, update.apex_mm[2]);
          s.BindBlob(6, update.feature_data);
        });
  });
  RETURN_IF_ERROR(written);
  return LoadCapture(update.session_id, update.pose_id);
}

}  // namespace calib::storage
