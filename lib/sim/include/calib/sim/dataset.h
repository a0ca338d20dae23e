// calib::sim dataset directory: the on-disk exchange format of a calibration data set
// (docs/calibration.md, "Dataset directory"). Used by the simulator (writer) and by the CLI
// and the service (reader).
//
//   DIR/poses.csv    pose,scan,q1_deg,...,qN_deg     one row per pose; `scan` is a scan file
//                    path relative to DIR (may be empty when points.csv gives the apex)
//   DIR/points.csv   pose,x_mm,y_mm,z_mm[,q1_deg,...,qN_deg]   measured apex positions
//                    (scanner frame) for users whose feature points come from elsewhere;
//                    the joint columns are optional when poses.csv has the pose
//   DIR/scans/       scan files written by the simulator (PLY)
//   DIR/truth/       simulator ground truth (ignored by the reader): nominal_model.yaml,
//                    true_model.yaml, truth.csv (pose, true apex, true joints),
//                    scanner_from_base.txt (4 x 4, row-major)
//
// At least one of poses.csv and points.csv must exist. Joint headers may be `qK_deg` or
// `qK` (degrees either way), numbered 1..N without gaps. Lines starting with '#' and blank
// lines are ignored; fields may be padded with spaces. Poses keep the order of the first
// file that names them (poses.csv, else points.csv).
#ifndef CALIB_SIM_DATASET_H_
#define CALIB_SIM_DATASET_H_

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "calib/sim/cell.h"

namespace calib::sim {

struct DatasetPose {
  std::string pose_id;
  std::string scan_file;  // relative to the directory; empty: none
  std::vector<double> joints_deg;
  std::optional<Eigen::Vector3d> apex_mm;  // from points.csv
};

struct Dataset {
  std::vector<DatasetPose> poses;
};

// Reads DIR. Errors: NotFound (no directory, or neither csv file), InvalidArgument naming
// the file and line (bad header, wrong column count, non-numeric or non-finite value,
// duplicate pose, a pose without joints, joints that differ between the two files, a
// scan path that escapes DIR or does not exist).
absl::StatusOr<Dataset> ReadDataset(const std::string& dir);

// Writes poses.csv (always) and points.csv (when some pose has an apex), creating DIR.
// Values are written with 17 significant digits (exact round trip).
absl::Status WriteDataset(const std::string& dir, const Dataset& dataset);

// Writes a simulated cell: the dataset (measured apexes, reported joints; scans as
// scans/<pose>.ply when the cell has rendered scans and `write_scans`) plus truth/.
absl::Status WriteCellDataset(const std::string& dir, const VirtualCell& cell,
                              bool write_scans = true);

}  // namespace calib::sim

#endif  // CALIB_SIM_DATASET_H_
