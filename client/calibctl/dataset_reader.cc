#include "dataset_reader.h"

#include <cctype>
#include <filesystem>
#include <set>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "calib/sim/dataset.h"

namespace calibctl {
namespace {

// The trailing decimal number of a pose id ("p007" -> 7), or -1.
int TrailingNumber(const std::string& id) {
  std::size_t start = id.size();
  while (start > 0 && std::isdigit(static_cast<unsigned char>(id[start - 1]))) --start;
  if (start == id.size() || id.size() - start > 9) return -1;
  int value = -1;
  if (!absl::SimpleAtoi(id.substr(start), &value)) return -1;
  return value;
}

}  // namespace

absl::StatusOr<Dataset> ReadDataset(const std::string& dir, bool prefer_points) {
  absl::StatusOr<calib::sim::Dataset> in = calib::sim::ReadDataset(dir);
  if (!in.ok()) return in.status();
  std::vector<int> ids;
  std::set<int> distinct;
  for (const auto& p : in->poses) {
    ids.push_back(TrailingNumber(p.pose_id));
    distinct.insert(ids.back());
  }
  const bool numbered = distinct.size() == ids.size() && !distinct.count(-1);
  Dataset out;
  for (std::size_t i = 0; i < in->poses.size(); ++i) {
    const calib::sim::DatasetPose& p = in->poses[i];
    DatasetPose pose;
    pose.pose_id = numbered ? ids[i] : static_cast<int>(i);
    pose.name = p.pose_id;
    pose.joints_deg = p.joints_deg;
    if (p.apex_mm.has_value()) {
      pose.has_apex = true;
      pose.apex_mm = {p.apex_mm->x(), p.apex_mm->y(), p.apex_mm->z()};
    }
    if (!p.scan_file.empty() && !(prefer_points && pose.has_apex)) {
      pose.scan_path = (std::filesystem::path(dir) / p.scan_file).string();
      pose.has_apex = false;  // the server estimates it from the scan
    }
    if (pose.scan_path.empty() && !pose.has_apex) {
      return absl::InvalidArgumentError(
          absl::StrCat("dataset ", dir, ": pose ", p.pose_id,
                       " has neither a scan file (poses.csv) nor a measured apex (points.csv)"));
    }
    out.poses.push_back(std::move(pose));
  }
  return out;
}

}  // namespace calibctl
