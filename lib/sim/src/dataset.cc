#include "calib/sim/dataset.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "absl/strings/ascii.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_split.h"
#include "absl/strings/strip.h"
#include "calib/cloud/scan_io.h"
#include "calib/kinematics/model_file.h"

namespace calib::sim {
namespace {

namespace fs = std::filesystem;

struct Table {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  std::vector<int> lines;  // 1-based line number of each row
};

absl::StatusOr<Table> ReadCsv(const fs::path& path) {
  std::ifstream in(path);
  if (!in) return absl::NotFoundError(absl::StrCat("cannot open ", path.string()));
  Table t;
  std::string line;
  int no = 0;
  while (std::getline(in, line)) {
    ++no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const absl::string_view s = absl::StripAsciiWhitespace(line);
    if (s.empty() || s[0] == '#') continue;
    std::vector<std::string> fields;
    for (absl::string_view f : absl::StrSplit(s, ',')) {
      fields.emplace_back(absl::StripAsciiWhitespace(f));
    }
    if (t.header.empty()) {
      t.header = std::move(fields);
      continue;
    }
    if (fields.size() != t.header.size()) {
      return absl::InvalidArgumentError(absl::StrFormat("%s line %d: %d fields, the header has %d",
                                                        path.string(), no, fields.size(),
                                                        t.header.size()));
    }
    t.rows.push_back(std::move(fields));
    t.lines.push_back(no);
  }
  if (t.header.empty()) {
    return absl::InvalidArgumentError(absl::StrCat(path.string(), ": no header line"));
  }
  return t;
}

// Joint columns starting at `first`: q1[_deg] .. qN[_deg]. Returns N.
absl::StatusOr<int> JointColumns(const Table& t, size_t first, const fs::path& path) {
  int n = 0;
  for (size_t c = first; c < t.header.size(); ++c) {
    const std::string want = absl::StrCat("q", n + 1);
    if (t.header[c] != want && t.header[c] != want + "_deg") {
      return absl::InvalidArgumentError(absl::StrFormat(
          "%s: header column %d is '%s', expected '%s_deg' (joint columns q1_deg..qN_deg, "
          "in degrees)",
          path.string(), c + 1, t.header[c], want));
    }
    ++n;
  }
  return n;
}

absl::StatusOr<double> Number(const std::string& s, const fs::path& path, int line,
                              const std::string& column) {
  double v = 0;
  if (!absl::SimpleAtod(s, &v) || !std::isfinite(v)) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "%s line %d, column %s: '%s' is not a finite number", path.string(), line, column, s));
  }
  return v;
}

std::string Num(double v) { return absl::StrFormat("%.17g", v); }

absl::Status WriteText(const fs::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) return absl::PermissionDeniedError(absl::StrCat("cannot write ", path.string()));
  out << text;
  if (!out) return absl::InternalError(absl::StrCat("writing ", path.string(), " failed"));
  return absl::OkStatus();
}

std::string JointHeader(int n) {
  std::string h;
  for (int k = 1; k <= n; ++k) absl::StrAppend(&h, ",q", k, "_deg");
  return h;
}

}  // namespace

absl::StatusOr<Dataset> ReadDataset(const std::string& dir) {
  const fs::path root(dir);
  std::error_code ec;
  if (!fs::is_directory(root, ec)) {
    return absl::NotFoundError(absl::StrCat("dataset directory '", dir, "' does not exist"));
  }
  const fs::path poses_path = root / "poses.csv";
  const fs::path points_path = root / "points.csv";
  const bool have_poses = fs::exists(poses_path, ec);
  const bool have_points = fs::exists(points_path, ec);
  if (!have_poses && !have_points) {
    return absl::NotFoundError(
        absl::StrCat("dataset directory '", dir, "' has neither poses.csv nor points.csv"));
  }
  Dataset ds;
  std::map<std::string, size_t> index;
  int num_joints = -1;
  if (have_poses) {
    auto t = ReadCsv(poses_path);
    if (!t.ok()) return t.status();
    if (t->header.size() < 3 || t->header[0] != "pose" || t->header[1] != "scan") {
      return absl::InvalidArgumentError(
          absl::StrCat(poses_path.string(), ": the header must be pose,scan,q1_deg,...,qN_deg"));
    }
    auto n = JointColumns(*t, 2, poses_path);
    if (!n.ok()) return n.status();
    num_joints = *n;
    for (size_t r = 0; r < t->rows.size(); ++r) {
      const auto& row = t->rows[r];
      const int line = t->lines[r];
      DatasetPose p;
      p.pose_id = row[0];
      if (p.pose_id.empty()) {
        return absl::InvalidArgumentError(
            absl::StrFormat("%s line %d: empty pose id", poses_path.string(), line));
      }
      if (index.count(p.pose_id)) {
        return absl::InvalidArgumentError(absl::StrFormat("%s line %d: duplicate pose '%s'",
                                                          poses_path.string(), line, p.pose_id));
      }
      p.scan_file = row[1];
      if (!p.scan_file.empty()) {
        const fs::path sp(p.scan_file);
        if (sp.is_absolute() || p.scan_file.find("..") != std::string::npos) {
          return absl::InvalidArgumentError(absl::StrFormat(
              "%s line %d: scan path '%s' must be relative to the dataset directory without "
              "'..'",
              poses_path.string(), line, p.scan_file));
        }
        if (!fs::exists(root / sp, ec)) {
          return absl::InvalidArgumentError(
              absl::StrFormat("%s line %d: scan file '%s' does not exist", poses_path.string(),
                              line, (root / sp).string()));
        }
      }
      for (int k = 0; k < num_joints; ++k) {
        auto v = Number(row[static_cast<size_t>(2 + k)], poses_path, line,
                        t->header[static_cast<size_t>(2 + k)]);
        if (!v.ok()) return v.status();
        p.joints_deg.push_back(*v);
      }
      index[p.pose_id] = ds.poses.size();
      ds.poses.push_back(std::move(p));
    }
  }
  if (have_points) {
    auto t = ReadCsv(points_path);
    if (!t.ok()) return t.status();
    if (t->header.size() < 4 || t->header[0] != "pose" || t->header[1] != "x_mm" ||
        t->header[2] != "y_mm" || t->header[3] != "z_mm") {
      return absl::InvalidArgumentError(absl::StrCat(
          points_path.string(), ": the header must be pose,x_mm,y_mm,z_mm[,q1_deg,...]"));
    }
    auto n = JointColumns(*t, 4, points_path);
    if (!n.ok()) return n.status();
    if (*n > 0 && num_joints >= 0 && *n != num_joints) {
      return absl::InvalidArgumentError(absl::StrFormat("%s has %d joint columns, poses.csv has %d",
                                                        points_path.string(), *n, num_joints));
    }
    std::map<std::string, bool> seen;
    for (size_t r = 0; r < t->rows.size(); ++r) {
      const auto& row = t->rows[r];
      const int line = t->lines[r];
      const std::string& id = row[0];
      if (id.empty()) {
        return absl::InvalidArgumentError(
            absl::StrFormat("%s line %d: empty pose id", points_path.string(), line));
      }
      if (seen[id]) {
        return absl::InvalidArgumentError(
            absl::StrFormat("%s line %d: duplicate pose '%s'", points_path.string(), line, id));
      }
      seen[id] = true;
      Eigen::Vector3d apex;
      for (int k = 0; k < 3; ++k) {
        auto v = Number(row[static_cast<size_t>(1 + k)], points_path, line,
                        t->header[static_cast<size_t>(1 + k)]);
        if (!v.ok()) return v.status();
        apex[k] = *v;
      }
      std::vector<double> q;
      for (int k = 0; k < *n; ++k) {
        auto v = Number(row[static_cast<size_t>(4 + k)], points_path, line,
                        t->header[static_cast<size_t>(4 + k)]);
        if (!v.ok()) return v.status();
        q.push_back(*v);
      }
      auto it = index.find(id);
      if (it == index.end()) {
        if (q.empty()) {
          return absl::InvalidArgumentError(absl::StrFormat(
              "%s line %d: pose '%s' has no joint values (add q1_deg.. columns or a "
              "poses.csv row)",
              points_path.string(), line, id));
        }
        DatasetPose p;
        p.pose_id = id;
        p.joints_deg = q;
        p.apex_mm = apex;
        index[id] = ds.poses.size();
        ds.poses.push_back(std::move(p));
        continue;
      }
      DatasetPose& p = ds.poses[it->second];
      if (!q.empty()) {
        for (size_t k = 0; k < q.size(); ++k) {
          if (std::abs(q[k] - p.joints_deg[k]) > 1e-9 * std::max(1.0, std::abs(q[k]))) {
            return absl::InvalidArgumentError(absl::StrFormat(
                "%s line %d: pose '%s' q%d_deg = %.17g differs from poses.csv (%.17g)",
                points_path.string(), line, id, k + 1, q[k], p.joints_deg[k]));
          }
        }
      }
      p.apex_mm = apex;
    }
  }
  return ds;
}

absl::Status WriteDataset(const std::string& dir, const Dataset& dataset) {
  const fs::path root(dir);
  std::error_code ec;
  fs::create_directories(root, ec);
  if (ec)
    return absl::PermissionDeniedError(absl::StrCat("cannot create ", dir, ": ", ec.message()));
  if (dataset.poses.empty()) return absl::InvalidArgumentError("the dataset has no poses");
  const int n = static_cast<int>(dataset.poses[0].joints_deg.size());
  std::string poses = absl::StrCat("pose,scan", JointHeader(n), "\n");
  std::string points = absl::StrCat("pose,x_mm,y_mm,z_mm", JointHeader(n), "\n");
  bool any_apex = false;
  for (const auto& p : dataset.poses) {
    if (static_cast<int>(p.joints_deg.size()) != n) {
      return absl::InvalidArgumentError(absl::StrFormat(
          "pose '%s' has %d joints, the first pose %d", p.pose_id, p.joints_deg.size(), n));
    }
    if (p.pose_id.empty() || p.pose_id.find_first_of(",\n\r#") != std::string::npos ||
        p.scan_file.find_first_of(",\n\r") != std::string::npos) {
      return absl::InvalidArgumentError(absl::StrCat(
          "pose id '", p.pose_id, "' or its scan path is empty or contains ',', '#' or a newline"));
    }
    std::string q;
    for (double v : p.joints_deg) absl::StrAppend(&q, ",", Num(v));
    absl::StrAppend(&poses, p.pose_id, ",", p.scan_file, q, "\n");
    if (p.apex_mm) {
      any_apex = true;
      absl::StrAppend(&points, p.pose_id, ",", Num(p.apex_mm->x()), ",", Num(p.apex_mm->y()), ",",
                      Num(p.apex_mm->z()), q, "\n");
    }
  }
  if (auto s = WriteText(root / "poses.csv", poses); !s.ok()) return s;
  if (any_apex) return WriteText(root / "points.csv", points);
  return absl::OkStatus();
}

absl::Status WriteCellDataset(const std::string& dir, const VirtualCell& cell, bool write_scans) {
  const fs::path root(dir);
  std::error_code ec;
  fs::create_directories(root / "truth", ec);
  if (ec)
    return absl::PermissionDeniedError(absl::StrCat("cannot create ", dir, ": ", ec.message()));
  Dataset ds;
  for (const CellPose& cp : cell.poses) {
    DatasetPose p;
    p.pose_id = cp.pose_id;
    p.joints_deg = cp.joints_deg;
    p.apex_mm = cp.measured_apex_mm;
    if (write_scans && cp.scan) {
      fs::create_directories(root / "scans", ec);
      p.scan_file = absl::StrCat("scans/", cp.pose_id, ".ply");
      if (auto s = cloud::WritePly((root / p.scan_file).string(), cp.scan->cloud); !s.ok()) {
        return s;
      }
    }
    ds.poses.push_back(std::move(p));
  }
  if (auto s = WriteDataset(dir, ds); !s.ok()) return s;
  const int n = cell.nominal.num_joints();
  std::string truth = absl::StrCat("pose,x_mm,y_mm,z_mm", JointHeader(n), "\n");
  for (const CellPose& cp : cell.poses) {
    absl::StrAppend(&truth, cp.pose_id, ",", Num(cp.true_apex_mm.x()), ",",
                    Num(cp.true_apex_mm.y()), ",", Num(cp.true_apex_mm.z()));
    for (double v : cp.true_joints_deg) absl::StrAppend(&truth, ",", Num(v));
    absl::StrAppend(&truth, "\n");
  }
  if (auto s = WriteText(root / "truth" / "truth.csv", truth); !s.ok()) return s;
  std::string t;
  for (int i = 0; i < 4; ++i) {
    for (int j = 0; j < 4; ++j) {
      absl::StrAppend(&t, j ? " " : "", Num(cell.scanner_from_base.matrix()(i, j)));
    }
    absl::StrAppend(&t, "\n");
  }
  if (auto s = WriteText(root / "truth" / "scanner_from_base.txt", t); !s.ok()) return s;
  if (auto s =
          kinematics::SaveModelFile((root / "truth" / "nominal_model.yaml").string(), cell.nominal);
      !s.ok()) {
    return s;
  }
  return kinematics::SaveModelFile((root / "truth" / "true_model.yaml").string(), cell.true_model);
}

}  // namespace calib::sim
