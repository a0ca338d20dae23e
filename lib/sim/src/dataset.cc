#include "calib/sim/dataset.h"

#include <filesystem>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "calib/base/file.h"
#include "calib/base/status_macros.h"
#include "calib/cloud/scan_io.h"
#include "calib/dataset/dataset.h"
#include "calib/kinematics/model_file.h"

namespace calib::sim {
namespace {

namespace fs = std::filesystem;

absl::Status WriteMatrix(const fs::path& path, const Eigen::Matrix4d& m) {
  std::string t;
  for (int i = 0; i < 4; ++i) {
    for (int j = 0; j < 4; ++j)
      absl::StrAppend(&t, j ? " " : "", absl::StrFormat("%.17g", m(i, j)));
    absl::StrAppend(&t, "\n");
  }
  return base::WriteStringToFile(path.string(), t);
}

}  // namespace

absl::Status WriteCellDataset(const std::string& dir, const VirtualCell& cell, bool write_scans) {
  const fs::path root(dir);
  std::error_code ec;
  fs::create_directories(root / "truth", ec);
  if (ec) {
    return absl::PermissionDeniedError(absl::StrCat("cannot create ", dir, ": ", ec.message()));
  }
  dataset::Dataset measured;
  dataset::Dataset truth;
  for (const CellPose& cp : cell.poses) {
    dataset::Pose p{cp.pose_id, "", cp.joints_deg, cp.measured_apex_mm, {}};
    dataset::Pose t{cp.pose_id, "", cp.true_joints_deg, cp.true_apex_mm, {}};
    for (size_t m = 0; m < cp.measured_markers_mm.size(); ++m) {
      const std::int32_t marker = static_cast<std::int32_t>(m + 1);
      p.markers.push_back({marker, cp.measured_markers_mm[m]});
      t.markers.push_back({marker, cp.true_markers_mm[m]});
    }
    if (write_scans && cp.scan) {
      fs::create_directories(root / "scans", ec);
      p.scan_file = absl::StrCat("scans/", dataset::PoseIdText(cp.pose_id), ".ply");
      RETURN_IF_ERROR(cloud::WritePly((root / p.scan_file).string(), cp.scan->cloud));
    }
    measured.poses.push_back(std::move(p));
    truth.poses.push_back(std::move(t));
  }
  RETURN_IF_ERROR(dataset::WriteDataset(dir, measured));
  RETURN_IF_ERROR(dataset::WritePointsCsv((root / "truth" / "truth.csv").string(), truth));
  RETURN_IF_ERROR(
      WriteMatrix(root / "truth" / "scanner_from_base.txt", cell.scanner_from_base.matrix()));
  RETURN_IF_ERROR(
      kinematics::SaveModelFile((root / "truth" / "nominal_model.yaml").string(), cell.nominal));
  return kinematics::SaveModelFile((root / "truth" / "true_model.yaml").string(), cell.true_model);
}

}  // namespace calib::sim
