// ReadCaptureSources: what calibctl upload sends for each pose.
#include <filesystem>

#include "absl/strings/str_format.h"
#include "calib/base/status_macros.h"
#include "calib/dataset/dataset.h"

namespace calib::dataset {

absl::StatusOr<std::vector<CaptureSource>> ReadCaptureSources(const std::string& dir,
                                                              bool prefer_points) {
  ASSIGN_OR_RETURN(Dataset ds, ReadDataset(dir));
  std::vector<CaptureSource> out;
  out.reserve(ds.poses.size());
  for (Pose& p : ds.poses) {
    CaptureSource c;
    c.pose_id = p.pose_id;
    c.joints_deg = std::move(p.joints_deg);
    if (!p.scan_file.empty() && !(prefer_points && p.apex_mm.has_value())) {
      if (!p.markers.empty()) {
        return absl::InvalidArgumentError(absl::StrFormat(
            "dataset %s: pose %d has a scan file and markers in points.csv; a scan upload "
            "carries no markers: upload the measured points instead (calibctl upload "
            "--use-points)",
            dir, p.pose_id));
      }
      c.scan_path = (std::filesystem::path(dir) / p.scan_file).string();
    } else if (p.apex_mm.has_value()) {
      c.apex_mm = p.apex_mm;
      c.markers = std::move(p.markers);
    } else {
      return absl::InvalidArgumentError(absl::StrFormat(
          "dataset %s: pose %d has neither a scan file (poses.csv) nor a measured apex "
          "(points.csv)",
          dir, p.pose_id));
    }
    out.push_back(std::move(c));
  }
  return out;
}

}  // namespace calib::dataset
