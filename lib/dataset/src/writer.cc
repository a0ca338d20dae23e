// WriteDataset, WritePosesCsv, WritePointsCsv, PoseIdText.
#include <filesystem>
#include <set>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "calib/base/status_macros.h"
#include "calib/dataset/dataset.h"
#include "csv.h"

namespace calib::dataset {
namespace {

namespace fs = std::filesystem;
using internal::FormatNumber;

// The number of joints of every pose, after checking ids, joint counts and scan paths.
absl::StatusOr<int> CheckWritable(const Dataset& dataset) {
  if (dataset.poses.empty()) return absl::InvalidArgumentError("the dataset has no poses");
  const int n = static_cast<int>(dataset.poses[0].joints_deg.size());
  std::set<std::int32_t> ids;
  for (const Pose& p : dataset.poses) {
    if (p.pose_id < 0) {
      return absl::InvalidArgumentError(
          absl::StrFormat("pose id %d is negative: pose ids are >= 0", p.pose_id));
    }
    if (!ids.insert(p.pose_id).second) {
      return absl::InvalidArgumentError(absl::StrFormat("duplicate pose id %d", p.pose_id));
    }
    if (static_cast<int>(p.joints_deg.size()) != n) {
      return absl::InvalidArgumentError(absl::StrFormat("pose %d has %d joints, the first pose %d",
                                                        p.pose_id, p.joints_deg.size(), n));
    }
    std::set<std::int32_t> markers;
    for (const MarkerPoint& m : p.markers) {
      if (m.marker < 1 || !markers.insert(m.marker).second || !p.apex_mm) {
        return absl::InvalidArgumentError(absl::StrFormat(
            "pose %d: marker %d is not >= 1, given twice, or without the pose's apex (marker 0)",
            p.pose_id, m.marker));
      }
    }
    if (p.scan_file.find_first_of(",\n\r") != std::string::npos) {
      return absl::InvalidArgumentError(
          absl::StrFormat("the scan path of pose %d contains ',' or a newline", p.pose_id));
    }
  }
  return n;
}

std::string Joints(const Pose& p) {
  std::string q;
  for (double v : p.joints_deg) absl::StrAppend(&q, ",", FormatNumber(v));
  return q;
}

// points.csv text of the poses with an apex (header only when none has one), with a marker
// column when some pose has markers.
std::string PointsText(const Dataset& dataset, int num_joints) {
  bool markers = false;
  for (const Pose& p : dataset.poses) markers = markers || !p.markers.empty();
  std::string points = absl::StrCat("pose,x_mm,y_mm,z_mm", markers ? ",marker" : "",
                                    internal::JointHeader(num_joints), "\n");
  auto row = [&](const Pose& p, const Eigen::Vector3d& x, std::int32_t marker) {
    absl::StrAppend(&points, PoseIdText(p.pose_id), ",", FormatNumber(x.x()), ",",
                    FormatNumber(x.y()), ",", FormatNumber(x.z()),
                    markers ? absl::StrCat(",", marker) : "", Joints(p), "\n");
  };
  for (const Pose& p : dataset.poses) {
    if (!p.apex_mm) continue;
    row(p, *p.apex_mm, 0);
    for (const MarkerPoint& m : p.markers) row(p, m.position_mm, m.marker);
  }
  return points;
}

// poses.csv text.
std::string PosesText(const Dataset& dataset, int num_joints) {
  std::string poses = absl::StrCat("pose,scan", internal::JointHeader(num_joints), "\n");
  for (const Pose& p : dataset.poses) {
    absl::StrAppend(&poses, PoseIdText(p.pose_id), ",", p.scan_file, Joints(p), "\n");
  }
  return poses;
}

}  // namespace

std::string PoseIdText(std::int32_t pose_id) { return absl::StrFormat("p%03d", pose_id); }

absl::Status WriteDataset(const std::string& dir, const Dataset& dataset) {
  const fs::path root(dir);
  std::error_code ec;
  fs::create_directories(root, ec);
  if (ec) {
    return absl::PermissionDeniedError(absl::StrCat("cannot create ", dir, ": ", ec.message()));
  }
  ASSIGN_OR_RETURN(const int n, CheckWritable(dataset));
  bool any_apex = false;
  for (const Pose& p : dataset.poses) any_apex = any_apex || p.apex_mm.has_value();
  RETURN_IF_ERROR(internal::WriteText(root / "poses.csv", PosesText(dataset, n)));
  if (any_apex) return internal::WriteText(root / "points.csv", PointsText(dataset, n));
  return absl::OkStatus();
}

absl::Status WritePosesCsv(const std::string& path, const Dataset& dataset) {
  ASSIGN_OR_RETURN(const int n, CheckWritable(dataset));
  return internal::WriteText(path, PosesText(dataset, n));
}

absl::Status WritePointsCsv(const std::string& path, const Dataset& dataset) {
  ASSIGN_OR_RETURN(const int n, CheckWritable(dataset));
  return internal::WriteText(path, PointsText(dataset, n));
}

}  // namespace calib::dataset
