#include "dataset_reader.h"

#include <filesystem>
#include <fstream>
#include <map>
#include <set>

#include "absl/strings/ascii.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_split.h"
#include "absl/strings/strip.h"
#include "nlohmann/json.hpp"

namespace calibctl {
namespace {

namespace fs = std::filesystem;

struct Csv {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  std::vector<int> line_numbers;
};

absl::StatusOr<Csv> ReadCsv(const fs::path& path) {
  std::ifstream in(path);
  if (!in) return absl::NotFoundError(absl::StrCat("cannot open ", path.string()));
  Csv csv;
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    absl::string_view view = absl::StripAsciiWhitespace(line);
    if (view.empty() || view.front() == '#') continue;
    std::vector<std::string> cells;
    for (absl::string_view c : absl::StrSplit(view, ',')) {
      cells.emplace_back(absl::StripAsciiWhitespace(c));
    }
    if (csv.header.empty()) {
      for (auto& c : cells) c = absl::AsciiStrToLower(c);
      csv.header = std::move(cells);
    } else {
      csv.rows.push_back(std::move(cells));
      csv.line_numbers.push_back(number);
    }
  }
  if (csv.header.empty()) {
    return absl::InvalidArgumentError(absl::StrCat(path.string(), " is empty (no header)"));
  }
  return csv;
}

int Column(const Csv& csv, const std::string& name) {
  for (std::size_t i = 0; i < csv.header.size(); ++i) {
    if (csv.header[i] == name) return static_cast<int>(i);
  }
  return -1;
}

std::vector<int> JointColumns(const Csv& csv) {
  std::vector<int> cols;
  for (int j = 1;; ++j) {
    const int c = Column(csv, absl::StrCat("q", j));
    if (c < 0) break;
    cols.push_back(c);
  }
  return cols;
}

absl::Status RowError(const fs::path& path, int line, const std::string& what) {
  return absl::InvalidArgumentError(absl::StrCat(path.string(), ":", line, ": ", what));
}

absl::Status Number(const Csv& csv, std::size_t r, int col, const fs::path& path, double* out) {
  const auto& row = csv.rows[r];
  if (col >= static_cast<int>(row.size())) {
    return RowError(path, csv.line_numbers[r],
                    absl::StrCat("missing column '", csv.header[col], "'"));
  }
  if (!absl::SimpleAtod(row[col], out)) {
    return RowError(path, csv.line_numbers[r],
                    absl::StrCat("column '", csv.header[col], "': '", row[col],
                                 "' is not a number"));
  }
  return absl::OkStatus();
}

absl::StatusOr<int> PoseId(const Csv& csv, std::size_t r, int col, const fs::path& path) {
  double v = 0;
  if (absl::Status s = Number(csv, r, col, path, &v); !s.ok()) return s;
  if (v < 0 || v != static_cast<int>(v)) {
    return RowError(path, csv.line_numbers[r],
                    absl::StrCat("pose id ", csv.rows[r][col], " is not an integer >= 0"));
  }
  return static_cast<int>(v);
}

}  // namespace

absl::StatusOr<Dataset> ReadDataset(const std::string& dir, bool prefer_points) {
  const fs::path root(dir);
  std::error_code ec;
  if (!fs::is_directory(root, ec)) {
    return absl::NotFoundError(absl::StrCat("dataset directory ", dir, " does not exist"));
  }
  const fs::path poses_path = root / "poses.csv";
  const fs::path points_path = root / "points.csv";
  const bool have_poses = fs::exists(poses_path, ec);
  const bool have_points = fs::exists(points_path, ec);
  if (!have_poses && !have_points) {
    return absl::NotFoundError(absl::StrCat(
        "dataset directory ", dir,
        " has neither poses.csv (pose,scan,q1..q6) nor points.csv (pose,x_mm,y_mm,z_mm)"));
  }
  Dataset dataset;
  const fs::path meta = root / "dataset.json";
  if (fs::exists(meta, ec)) {
    std::ifstream in(meta);
    nlohmann::json j = nlohmann::json::parse(in, nullptr, false);
    if (j.is_discarded() || !j.is_object()) {
      return absl::InvalidArgumentError(absl::StrCat(meta.string(), " is not a JSON object"));
    }
    if (j.contains("robot_model") && j["robot_model"].is_string()) {
      dataset.robot_model = j["robot_model"].get<std::string>();
    }
    if (j.contains("jig_leg_length_mm") && j["jig_leg_length_mm"].is_number()) {
      dataset.jig_leg_length_mm = j["jig_leg_length_mm"].get<double>();
    }
  }

  // Joints by pose id from poses.csv (needed by both modes).
  std::map<int, std::vector<double>> joints_by_pose;
  std::map<int, std::string> scan_by_pose;
  std::vector<int> pose_order;
  if (have_poses) {
    absl::StatusOr<Csv> csv = ReadCsv(poses_path);
    if (!csv.ok()) return csv.status();
    const int pose_col = Column(*csv, "pose");
    const int scan_col = Column(*csv, "scan");
    const std::vector<int> q = JointColumns(*csv);
    if (pose_col < 0 || q.empty()) {
      return absl::InvalidArgumentError(absl::StrCat(
          poses_path.string(), ": header must have 'pose' and q1..qN columns, got '",
          absl::StrJoin(csv->header, ","), "'"));
    }
    for (std::size_t r = 0; r < csv->rows.size(); ++r) {
      absl::StatusOr<int> id = PoseId(*csv, r, pose_col, poses_path);
      if (!id.ok()) return id.status();
      if (joints_by_pose.count(*id)) {
        return RowError(poses_path, csv->line_numbers[r], absl::StrCat("duplicate pose ", *id));
      }
      std::vector<double> joints(q.size());
      for (std::size_t j = 0; j < q.size(); ++j) {
        if (absl::Status s = Number(*csv, r, q[j], poses_path, &joints[j]); !s.ok()) return s;
      }
      joints_by_pose[*id] = std::move(joints);
      if (scan_col >= 0 && scan_col < static_cast<int>(csv->rows[r].size()) &&
          !csv->rows[r][scan_col].empty()) {
        const fs::path scan(csv->rows[r][scan_col]);
        scan_by_pose[*id] = (scan.is_absolute() ? scan : root / scan).string();
      }
      pose_order.push_back(*id);
    }
  }

  const bool use_points = have_points && (prefer_points || scan_by_pose.empty());
  if (!use_points) {
    for (int id : pose_order) {
      auto scan = scan_by_pose.find(id);
      if (scan == scan_by_pose.end()) {
        return absl::InvalidArgumentError(
            absl::StrCat(poses_path.string(), ": pose ", id, " has no scan file"));
      }
      DatasetPose pose;
      pose.pose_id = id;
      pose.joints_deg = joints_by_pose[id];
      pose.scan_path = scan->second;
      dataset.poses.push_back(std::move(pose));
    }
    return dataset;
  }

  absl::StatusOr<Csv> csv = ReadCsv(points_path);
  if (!csv.ok()) return csv.status();
  const int pose_col = Column(*csv, "pose");
  const int x = Column(*csv, "x_mm"), y = Column(*csv, "y_mm"), z = Column(*csv, "z_mm");
  const std::vector<int> q = JointColumns(*csv);
  if (pose_col < 0 || x < 0 || y < 0 || z < 0) {
    return absl::InvalidArgumentError(absl::StrCat(
        points_path.string(), ": header must have pose,x_mm,y_mm,z_mm, got '",
        absl::StrJoin(csv->header, ","), "'"));
  }
  std::set<int> seen;
  for (std::size_t r = 0; r < csv->rows.size(); ++r) {
    absl::StatusOr<int> id = PoseId(*csv, r, pose_col, points_path);
    if (!id.ok()) return id.status();
    if (!seen.insert(*id).second) {
      return RowError(points_path, csv->line_numbers[r], absl::StrCat("duplicate pose ", *id));
    }
    DatasetPose pose;
    pose.pose_id = *id;
    pose.has_apex = true;
    for (int k = 0; k < 3; ++k) {
      if (absl::Status s = Number(*csv, r, std::array<int, 3>{x, y, z}[k], points_path,
                                  &pose.apex_mm[k]);
          !s.ok()) {
        return s;
      }
    }
    if (!q.empty()) {
      pose.joints_deg.resize(q.size());
      for (std::size_t j = 0; j < q.size(); ++j) {
        if (absl::Status s = Number(*csv, r, q[j], points_path, &pose.joints_deg[j]); !s.ok()) {
          return s;
        }
      }
    } else {
      auto it = joints_by_pose.find(*id);
      if (it == joints_by_pose.end()) {
        return RowError(points_path, csv->line_numbers[r],
                        absl::StrCat("pose ", *id,
                                     " has no joint angles (no q1..qN columns here and no row "
                                     "in poses.csv)"));
      }
      pose.joints_deg = it->second;
    }
    dataset.poses.push_back(std::move(pose));
  }
  return dataset;
}

}  // namespace calibctl
