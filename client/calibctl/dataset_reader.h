// A dataset directory (calib/sim/dataset.h: poses.csv with scans, and/or points.csv with
// measured apexes) as the upload command needs it: integer pose ids, absolute scan paths.
#ifndef CALIB_CLIENT_CALIBCTL_DATASET_READER_H_
#define CALIB_CLIENT_CALIBCTL_DATASET_READER_H_

#include <array>
#include <string>
#include <vector>

#include "absl/status/statusor.h"

namespace calibctl {

struct DatasetPose {
  int pose_id = 0;
  std::string name;  // the dataset's pose id, e.g. "p001"
  std::vector<double> joints_deg;
  std::string scan_path;  // empty: upload the measured apex
  bool has_apex = false;
  std::array<double, 3> apex_mm = {0, 0, 0};
};

struct Dataset {
  std::vector<DatasetPose> poses;  // in file order
  std::string robot_model;         // unknown from the directory: the --robot flag decides
  double jig_leg_length_mm = 0.0;
};

// Reads `dir` with calib::sim::ReadDataset. Pose ids become integers: the number in the
// id ("p007" -> 7, "12" -> 12) when every id has one and they are distinct, else the
// 0-based row index. A pose with a scan uploads the scan unless `prefer_points` and it
// has a measured apex. Errors are ReadDataset's (NotFound, InvalidArgument with file and
// line), or InvalidArgument for a pose with neither scan nor apex.
absl::StatusOr<Dataset> ReadDataset(const std::string& dir, bool prefer_points = false);

}  // namespace calibctl

#endif  // CALIB_CLIENT_CALIBCTL_DATASET_READER_H_
