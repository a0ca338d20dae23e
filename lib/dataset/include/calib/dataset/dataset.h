// calib::dataset: the dataset directory, the on-disk exchange format of a calibration data
// set (docs/calibration.md, "Dataset directory"). Written by the simulator
// (calib/sim/dataset.h adds its ground truth), read by calibctl (upload) and the tests.
//
//   DIR/poses.csv    pose,scan,q1_deg,...,qN_deg     one row per pose; `scan` is a scan file
//                    path relative to DIR (may be empty when points.csv gives the apex)
//   DIR/points.csv   pose,x_mm,y_mm,z_mm[,marker][,q1_deg,...,qN_deg]   measured apex
//                    positions (scanner frame) for users whose feature points come from
//                    elsewhere; the joint columns are optional when poses.csv has the pose.
//                    With a `marker` column (an integer >= 0; 0 is the model's tool point,
//                    the apex) a pose may have one row per marker: several markers measured
//                    at one pose (a tracker with several reflectors), whose offsets the
//                    calibration identifies (calibration/options.h, marker_offsets_mm).
//   DIR/scans/       scan files written by the simulator (PLY)
//   DIR/truth/       simulator ground truth (ignored by the reader)
//
// At least one of poses.csv and points.csv must exist. Joint headers may be `qK_deg` or
// `qK` (degrees either way), numbered 1..N without gaps. Lines starting with '#' and blank
// lines are ignored; fields may be padded with spaces. Poses keep the order of the first
// file that names them (poses.csv, else points.csv).
//
// Pose ids. In memory a pose id is the API's int32 (>= 0). In the files it is text that
// ends in a decimal number, and that number is the id: "p007" -> 7, "12" -> 12,
// "pose-3" -> 3. An id without a trailing number, one above 2147483647, and two ids
// with the same number ("p1" and "p001", in one file or across the two) are errors: the
// files are joined by id, so write a pose's id the same way in both. The writer writes "p%03d"
// ("p007", "p1234"), the simulator's style.
#ifndef CALIB_DATASET_DATASET_H_
#define CALIB_DATASET_DATASET_H_

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"

namespace calib::dataset {

// A measured point of a marker other than the tool point (points.csv rows with marker >= 1).
struct MarkerPoint {
  std::int32_t marker = 1;                                // >= 1
  Eigen::Vector3d position_mm = Eigen::Vector3d::Zero();  // scanner frame
};

// One pose of a dataset directory.
struct Pose {
  std::int32_t pose_id = 0;                // >= 0 (see "Pose ids" above)
  std::string scan_file;                   // relative to the directory; empty: none
  std::vector<double> joints_deg;          // the controller's joint values [deg]
  std::optional<Eigen::Vector3d> apex_mm;  // measured apex (marker 0), scanner frame
  std::vector<MarkerPoint> markers;        // markers >= 1 (points.csv), in file order
};

struct Dataset {
  std::vector<Pose> poses;  // in file order
};

// Reads DIR. Errors: NotFound (no directory, or neither csv file); InvalidArgument naming
// the file and line for a bad header, a wrong column count, a non-numeric or non-finite
// value, an empty pose id, a pose id without a number (or above the int32 range), two
// ids with the same number, a pose without joints, joints that differ between the two
// files, or a scan path that escapes DIR or does not exist; with a marker column also a
// marker that is not an integer >= 0, a (pose, marker) given twice, or a pose whose markers
// have no marker 0 row.
absl::StatusOr<Dataset> ReadDataset(const std::string& dir);

// Writes poses.csv (always) and points.csv (when some pose has an apex), creating DIR.
// Values are written with 17 significant digits (an exact round trip), ids as
// PoseIdText. Errors: InvalidArgument for no poses, a negative or duplicate pose id, joint
// counts that differ between poses, or a scan path with ',' or a newline;
// PermissionDenied / Internal when DIR or a file cannot be written.
absl::Status WriteDataset(const std::string& dir, const Dataset& dataset);

// Writes one poses.csv-format file (`pose,scan,q1_deg,...`) at `path` (calibctl plan: the
// poses to drive, scan column empty). Errors as WriteDataset.
absl::Status WritePosesCsv(const std::string& path, const Dataset& dataset);

// Writes one points.csv-format file (`pose,x_mm,y_mm,z_mm,q1_deg,...`) at `path` with the
// poses that have an apex (the simulator's truth/truth.csv uses it). Errors as
// WriteDataset.
absl::Status WritePointsCsv(const std::string& path, const Dataset& dataset);

// The file text of a pose id: "p%03d" ("p001", "p064", "p1234").
std::string PoseIdText(std::int32_t pose_id);

// The id of a pose id text ("p007" -> 7; see "Pose ids"). InvalidArgument naming `text`
// when it has no trailing number or the number exceeds 2147483647.
absl::StatusOr<std::int32_t> ParsePoseId(std::string_view text);

// What to send to the service for one pose: its scan file or its measured apex (and the
// pose's other markers).
struct CaptureSource {
  std::int32_t pose_id = 0;
  std::vector<double> joints_deg;
  std::string scan_path;                   // DIR/scan_file; empty: send apex_mm
  std::optional<Eigen::Vector3d> apex_mm;  // set exactly when scan_path is empty
  std::vector<MarkerPoint> markers;        // with apex_mm only
};

// Reads DIR (ReadDataset) and picks, for every pose in file order, the scan (which the
// service estimates the apex from) or, when the pose has no scan or `prefer_points` and
// it has a measured apex, the apex of points.csv (with the pose's markers). Errors:
// ReadDataset's, or InvalidArgument for a pose with neither a scan nor an apex, or with a
// scan and markers without `prefer_points` (a scan upload carries no markers).
absl::StatusOr<std::vector<CaptureSource>> ReadCaptureSources(const std::string& dir,
                                                              bool prefer_points = false);

}  // namespace calib::dataset

#endif  // CALIB_DATASET_DATASET_H_
