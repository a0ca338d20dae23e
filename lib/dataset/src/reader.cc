// ReadDataset and ParsePoseId: poses.csv, then points.csv joined by pose id.
#include <cctype>
#include <cmath>
#include <filesystem>
#include <map>
#include <optional>
#include <set>
#include <utility>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "calib/base/status_macros.h"
#include "calib/base/text.h"
#include "calib/dataset/dataset.h"
#include "csv.h"

namespace calib::dataset {
namespace {

namespace fs = std::filesystem;
using internal::Table;

// The poses read so far, by id, with the text and line that introduced each id.
struct Index {
  struct Entry {
    std::size_t pose = 0;  // index into Dataset::poses
    std::string text;
    std::string where;  // "poses.csv line 3"
  };
  std::map<std::int32_t, Entry> by_id;
};

// The id of row `row` (column 0). Errors name the file and line.
absl::StatusOr<std::int32_t> RowPoseId(const Table& t, std::size_t row) {
  const std::string& text = t.rows[row][0];
  if (text.empty()) {
    return absl::InvalidArgumentError(
        absl::StrFormat("%s line %d: empty pose id", t.path.string(), t.lines[row]));
  }
  absl::StatusOr<std::int32_t> id = ParsePoseId(text);
  if (!id.ok()) {
    return absl::InvalidArgumentError(
        absl::StrFormat("%s line %d: %s", t.path.string(), t.lines[row], id.status().message()));
  }
  return *id;
}

// InvalidArgument when `id` (text in row `row`) was already seen in this file.
absl::Status CheckNewInFile(const Table& t, std::size_t row, std::int32_t id,
                            std::map<std::int32_t, std::size_t>* seen) {
  const auto [it, inserted] = seen->emplace(id, row);
  if (inserted) return absl::OkStatus();
  const std::string& text = t.rows[row][0];
  const std::string& first = t.rows[it->second][0];
  if (text == first) {
    return absl::InvalidArgumentError(absl::StrFormat("%s line %d: duplicate pose '%s'",
                                                      t.path.string(), t.lines[row],
                                                      base::QuoteForMessage(text)));
  }
  return absl::InvalidArgumentError(absl::StrFormat(
      "%s line %d: pose '%s' has the same number %d as pose '%s' on line %d (pose ids are the "
      "numbers in the ids and must be distinct)",
      t.path.string(), t.lines[row], base::QuoteForMessage(text), id, base::QuoteForMessage(first),
      t.lines[it->second]));
}

absl::Status CheckScanPath(const fs::path& root, const Table& t, std::size_t row) {
  const std::string& scan = t.rows[row][1];
  if (scan.empty()) return absl::OkStatus();
  const fs::path sp(scan);
  if (sp.is_absolute() || scan.find("..") != std::string::npos) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "%s line %d: scan path '%s' must be relative to the dataset directory without '..'",
        t.path.string(), t.lines[row], base::QuoteForMessage(scan)));
  }
  std::error_code ec;
  if (!fs::exists(root / sp, ec)) {
    return absl::InvalidArgumentError(absl::StrFormat("%s line %d: scan file '%s' does not exist",
                                                      t.path.string(), t.lines[row],
                                                      (root / sp).string()));
  }
  return absl::OkStatus();
}

// poses.csv: every row becomes a pose. Returns the number of joint columns.
absl::StatusOr<int> ReadPoses(const fs::path& root, Dataset* ds, Index* index) {
  ASSIGN_OR_RETURN(const Table t, internal::ReadCsv(root / "poses.csv"));
  if (t.header.size() < 3 || t.header[0] != "pose" || t.header[1] != "scan") {
    return absl::InvalidArgumentError(
        absl::StrCat(t.path.string(), ": the header must be pose,scan,q1_deg,...,qN_deg"));
  }
  ASSIGN_OR_RETURN(const int num_joints, internal::JointColumns(t, 2));
  std::map<std::int32_t, std::size_t> seen;
  for (std::size_t r = 0; r < t.rows.size(); ++r) {
    Pose p;
    ASSIGN_OR_RETURN(p.pose_id, RowPoseId(t, r));
    RETURN_IF_ERROR(CheckNewInFile(t, r, p.pose_id, &seen));
    RETURN_IF_ERROR(CheckScanPath(root, t, r));
    p.scan_file = t.rows[r][1];
    ASSIGN_OR_RETURN(p.joints_deg, internal::Numbers(t, r, 2, num_joints));
    index->by_id[p.pose_id] = {ds->poses.size(), t.rows[r][0],
                               absl::StrCat("poses.csv line ", t.lines[r])};
    ds->poses.push_back(std::move(p));
  }
  return num_joints;
}

// The marker of row r (column c): an integer >= 0.
absl::StatusOr<std::int32_t> RowMarker(const Table& t, std::size_t r, std::size_t c) {
  std::int32_t m = 0;
  if (!absl::SimpleAtoi(t.rows[r][c], &m) || m < 0) {
    return absl::InvalidArgumentError(
        absl::StrFormat("%s line %d: marker '%s' is not an integer >= 0 (0 is the tool point)",
                        t.path.string(), t.lines[r], base::QuoteForMessage(t.rows[r][c])));
  }
  return m;
}

// points.csv: adds the apex (and markers) to the poses of poses.csv, or new poses (with
// joints).
absl::Status ReadPoints(const fs::path& root, int poses_joints, Dataset* ds, Index* index) {
  ASSIGN_OR_RETURN(const Table t, internal::ReadCsv(root / "points.csv"));
  if (t.header.size() < 4 || t.header[0] != "pose" || t.header[1] != "x_mm" ||
      t.header[2] != "y_mm" || t.header[3] != "z_mm") {
    return absl::InvalidArgumentError(absl::StrCat(
        t.path.string(), ": the header must be pose,x_mm,y_mm,z_mm[,marker][,q1_deg,...]"));
  }
  const bool has_marker = t.header.size() > 4 && t.header[4] == "marker";
  const std::size_t first_joint = has_marker ? 5 : 4;
  ASSIGN_OR_RETURN(const int n, internal::JointColumns(t, first_joint));
  if (n > 0 && poses_joints >= 0 && n != poses_joints) {
    return absl::InvalidArgumentError(absl::StrFormat("%s has %d joint columns, poses.csv has %d",
                                                      t.path.string(), n, poses_joints));
  }
  std::map<std::int32_t, std::size_t> seen;                                  // without markers
  std::map<std::pair<std::int32_t, std::int32_t>, std::size_t> seen_marker;  // with
  std::set<std::int32_t> with_markers;
  for (std::size_t r = 0; r < t.rows.size(); ++r) {
    const std::string& text = t.rows[r][0];
    ASSIGN_OR_RETURN(const std::int32_t id, RowPoseId(t, r));
    std::int32_t marker = 0;
    if (has_marker) {
      ASSIGN_OR_RETURN(marker, RowMarker(t, r, 4));
      const auto [at, added] = seen_marker.emplace(std::make_pair(id, marker), r);
      if (!added) {
        return absl::InvalidArgumentError(
            absl::StrFormat("%s line %d: pose '%s' marker %d is also on line %d", t.path.string(),
                            t.lines[r], base::QuoteForMessage(text), marker, t.lines[at->second]));
      }
      if (marker > 0) with_markers.insert(id);
    } else {
      RETURN_IF_ERROR(CheckNewInFile(t, r, id, &seen));
    }
    ASSIGN_OR_RETURN(const std::vector<double> xyz, internal::Numbers(t, r, 1, 3));
    ASSIGN_OR_RETURN(const std::vector<double> q, internal::Numbers(t, r, first_joint, n));
    const Eigen::Vector3d point(xyz[0], xyz[1], xyz[2]);
    auto it = index->by_id.find(id);
    if (it == index->by_id.end()) {
      if (q.empty()) {
        return absl::InvalidArgumentError(
            absl::StrFormat("%s line %d: pose '%s' has no joint values (add q1_deg.. columns or a "
                            "poses.csv row)",
                            t.path.string(), t.lines[r], base::QuoteForMessage(text)));
      }
      index->by_id[id] = {ds->poses.size(), text, absl::StrCat("points.csv line ", t.lines[r])};
      ds->poses.push_back({id, "", q, std::nullopt, {}});
      it = index->by_id.find(id);
    }
    if (it->second.text != text) {
      return absl::InvalidArgumentError(absl::StrFormat(
          "%s line %d: pose '%s' has the same number %d as pose '%s' (%s); write the same id "
          "in both files",
          t.path.string(), t.lines[r], base::QuoteForMessage(text), id,
          base::QuoteForMessage(it->second.text), it->second.where));
    }
    Pose& p = ds->poses[it->second.pose];
    for (std::size_t k = 0; k < q.size(); ++k) {
      if (std::abs(q[k] - p.joints_deg[k]) > 1e-9 * std::max(1.0, std::abs(q[k]))) {
        return absl::InvalidArgumentError(
            absl::StrFormat("%s line %d: pose '%s' q%d_deg = %.17g differs from %s (%.17g)",
                            t.path.string(), t.lines[r], base::QuoteForMessage(text), k + 1, q[k],
                            it->second.where, p.joints_deg[k]));
      }
    }
    if (marker == 0) {
      p.apex_mm = point;
    } else {
      p.markers.push_back({marker, point});
    }
  }
  for (std::int32_t id : with_markers) {
    const Pose& p = ds->poses[index->by_id[id].pose];
    if (!p.apex_mm) {
      return absl::InvalidArgumentError(absl::StrFormat(
          "%s: pose '%s' has markers but no marker 0 row (marker 0 is the model's tool point; "
          "number the markers from 0)",
          t.path.string(), base::QuoteForMessage(index->by_id[id].text)));
    }
  }
  return absl::OkStatus();
}

}  // namespace

absl::StatusOr<std::int32_t> ParsePoseId(std::string_view id_text) {
  const absl::string_view text(id_text.data(), id_text.size());
  std::size_t start = text.size();
  while (start > 0 && std::isdigit(static_cast<unsigned char>(text[start - 1]))) --start;
  std::int32_t id = 0;
  if (start == text.size()) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "pose id '%s' has no number (a pose id is a number, optionally after a prefix: '12', "
        "'p012')",
        base::QuoteForMessage(text)));
  }
  if (!absl::SimpleAtoi(text.substr(start), &id)) {
    return absl::InvalidArgumentError(
        absl::StrFormat("pose id '%s': its number is more than 2147483647 (the largest int32)",
                        base::QuoteForMessage(text)));
  }
  return id;
}

absl::StatusOr<Dataset> ReadDataset(const std::string& dir) {
  const fs::path root(dir);
  std::error_code ec;
  if (!fs::is_directory(root, ec)) {
    return absl::NotFoundError(absl::StrCat("dataset directory '", dir, "' does not exist"));
  }
  const bool have_poses = fs::exists(root / "poses.csv", ec);
  const bool have_points = fs::exists(root / "points.csv", ec);
  if (!have_poses && !have_points) {
    return absl::NotFoundError(
        absl::StrCat("dataset directory '", dir, "' has neither poses.csv nor points.csv"));
  }
  Dataset ds;
  Index index;
  int num_joints = -1;
  if (have_poses) {
    ASSIGN_OR_RETURN(num_joints, ReadPoses(root, &ds, &index));
  }
  if (have_points) RETURN_IF_ERROR(ReadPoints(root, num_joints, &ds, &index));
  return ds;
}

}  // namespace calib::dataset
