// Reading a dataset directory (the format of docs/dataset.md, written by `calibctl
// simulate` and calib::sim): `poses.csv` with the header `pose,scan,q1,...,qN` (scan: a
// file name relative to the directory, joint angles in degrees), and/or `points.csv` with
// `pose,x_mm,y_mm,z_mm[,q1..qN]` (measured apex positions; joint angles from its own q
// columns or else from poses.csv). Columns are found by name, so extra columns are fine.
#ifndef CALIB_CLIENT_CALIBCTL_DATASET_READER_H_
#define CALIB_CLIENT_CALIBCTL_DATASET_READER_H_

#include <array>
#include <string>
#include <vector>

#include "absl/status/statusor.h"

namespace calibctl {

struct DatasetPose {
  int pose_id = 0;
  std::vector<double> joints_deg;
  std::string scan_path;  // absolute or relative to the cwd; empty when has_apex
  bool has_apex = false;  // from points.csv
  std::array<double, 3> apex_mm = {0, 0, 0};
};

struct Dataset {
  std::vector<DatasetPose> poses;  // in file order
  // From an optional `dataset.json` ({"robot_model": ..., "jig_leg_length_mm": ...});
  // empty / 0 when absent.
  std::string robot_model;
  double jig_leg_length_mm = 0.0;
};

// Reads `dir`. Prefers scans (poses.csv with a scan column) when both files exist and
// `prefer_points` is false. NotFound when neither file exists; InvalidArgument naming the
// file and line for a malformed row (bad number, missing column, duplicate pose id).
absl::StatusOr<Dataset> ReadDataset(const std::string& dir, bool prefer_points = false);

}  // namespace calibctl

#endif  // CALIB_CLIENT_CALIBCTL_DATASET_READER_H_
