// calibctl compensate (--job JOB | --model FILE) --targets FILE.csv [-o FILE] [--json]:
// corrected joints for targets (CompensationService; docs/compensation.md, docs/cli.md).
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/strings/ascii.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_split.h"
#include "absl/strings/strip.h"
#include "calib/base/file.h"
#include "service_common.h"

namespace calibctl {
namespace {

struct CompensateOptions {
  std::string job;
  std::string model;    // calibrated model file
  std::string nominal;  // with --model: a robot name or a model file
  std::string targets;  // CSV
  std::string out;      // CSV of the results
  bool json = false;
  int max_iterations = 0;
  double residual_limit_mm = 0;
  double residual_limit_deg = 0;
  double max_correction_deg = 0;
  std::string alignment;  // rigid-fit | none
};

// A targets file: the request's targets and each target's label (the `target` column, or
// its 1-based row number).
struct TargetsFile {
  std::vector<v1::CompensationTarget> targets;
  std::vector<std::string> labels;
};

// Column name -> role: "q<i>" / "q<i>_deg" (joint i, 1-based), x_mm.., rx_deg.., target.
struct Columns {
  std::map<int, size_t> joints;  // joint number -> column
  std::optional<size_t> label;
  std::optional<size_t> pos[3];
  std::optional<size_t> rot[3];
};

absl::StatusOr<Columns> ParseHeader(const std::vector<std::string>& names,
                                    const std::string& where) {
  static const char* kPos[3] = {"x_mm", "y_mm", "z_mm"};
  static const char* kRot[3] = {"rx_deg", "ry_deg", "rz_deg"};
  Columns c;
  for (size_t i = 0; i < names.size(); ++i) {
    const std::string& n = names[i];
    bool known = false;
    if (n == "target") {
      c.label = i;
      known = true;
    }
    for (int k = 0; k < 3; ++k) {
      if (n == kPos[k]) c.pos[k] = i, known = true;
      if (n == kRot[k]) c.rot[k] = i, known = true;
    }
    int joint = 0;
    if (!known && n.size() > 1 && n[0] == 'q' &&
        absl::SimpleAtoi(absl::StripSuffix(absl::string_view(n).substr(1), "_deg"), &joint) &&
        joint >= 1 && joint <= 12) {
      if (c.joints.count(joint) != 0) {
        return absl::InvalidArgumentError(absl::StrCat(where, ": column q", joint, " twice"));
      }
      c.joints[joint] = i;
      known = true;
    }
    if (!known) {
      return absl::InvalidArgumentError(
          absl::StrCat(where, ": unknown column '", n.substr(0, 40),
                       "' (columns: q1..qN, x_mm,y_mm,z_mm, rx_deg,ry_deg,rz_deg, target)"));
    }
  }
  if (c.joints.empty()) {
    return absl::InvalidArgumentError(
        absl::StrCat(where,
                     ": no joint columns: give q1..qN (the nominal joints, or the seed joints of "
                     "x_mm,y_mm,z_mm targets)"));
  }
  for (int j = 1; j <= static_cast<int>(c.joints.size()); ++j) {
    if (c.joints.count(j) == 0) {
      return absl::InvalidArgumentError(absl::StrCat(where, ": joint columns must be q1..q",
                                                     c.joints.size(), ", q", j, " is missing"));
    }
  }
  const int npos = (c.pos[0] ? 1 : 0) + (c.pos[1] ? 1 : 0) + (c.pos[2] ? 1 : 0);
  const int nrot = (c.rot[0] ? 1 : 0) + (c.rot[1] ? 1 : 0) + (c.rot[2] ? 1 : 0);
  if (npos != 0 && npos != 3) {
    return absl::InvalidArgumentError(absl::StrCat(where, ": give all of x_mm,y_mm,z_mm or none"));
  }
  if (nrot != 0 && nrot != 3) {
    return absl::InvalidArgumentError(
        absl::StrCat(where, ": give all of rx_deg,ry_deg,rz_deg or none"));
  }
  if (nrot == 3 && npos == 0) {
    return absl::InvalidArgumentError(
        absl::StrCat(where, ": rx_deg,ry_deg,rz_deg need x_mm,y_mm,z_mm"));
  }
  return c;
}

absl::StatusOr<double> Number(const std::vector<std::string>& cells, size_t column,
                              const std::string& name, const std::string& where) {
  double v = 0;
  if (!absl::SimpleAtod(cells[column], &v) || !std::isfinite(v)) {
    return absl::InvalidArgumentError(absl::StrCat(
        where, ": ", name, " = '", cells[column].substr(0, 40), "' is not a finite number"));
  }
  return v;
}

absl::StatusOr<TargetsFile> ReadTargets(const std::string& path) {
  absl::StatusOr<std::string> text = calib::base::ReadFileToString(path, "targets file");
  if (!text.ok()) return text.status();
  TargetsFile file;
  std::optional<Columns> columns;
  size_t width = 0;
  int line_no = 0;
  for (absl::string_view raw : absl::StrSplit(*text, '\n')) {
    ++line_no;
    const std::string where = absl::StrCat(path, ":", line_no);
    const absl::string_view line = absl::StripAsciiWhitespace(raw);
    if (line.empty() || line[0] == '#') continue;
    std::vector<std::string> cells;
    for (absl::string_view cell : absl::StrSplit(line, ',')) {
      cells.emplace_back(absl::StripAsciiWhitespace(cell));
    }
    if (!columns) {
      absl::StatusOr<Columns> c = ParseHeader(cells, where);
      if (!c.ok()) return c.status();
      columns = *c;
      width = cells.size();
      continue;
    }
    if (cells.size() != width) {
      return absl::InvalidArgumentError(
          absl::StrFormat("%s: %d values, the header has %d columns", where, cells.size(), width));
    }
    v1::CompensationTarget& t = file.targets.emplace_back();
    for (const auto& [joint, col] : columns->joints) {
      absl::StatusOr<double> q = Number(cells, col, absl::StrCat("q", joint), where);
      if (!q.ok()) return q.status();
      t.add_joints_deg(*q);
    }
    static const char* kPos[3] = {"x_mm", "y_mm", "z_mm"};
    static const char* kRot[3] = {"rx_deg", "ry_deg", "rz_deg"};
    double p[3] = {0, 0, 0};
    double r[3] = {0, 0, 0};
    for (int k = 0; k < 3; ++k) {
      if (columns->pos[k]) {
        absl::StatusOr<double> v = Number(cells, *columns->pos[k], kPos[k], where);
        if (!v.ok()) return v.status();
        p[k] = *v;
      }
      if (columns->rot[k]) {
        absl::StatusOr<double> v = Number(cells, *columns->rot[k], kRot[k], where);
        if (!v.ok()) return v.status();
        r[k] = *v;
      }
    }
    if (columns->pos[0]) {
      t.mutable_position_mm()->set_x(p[0]);
      t.mutable_position_mm()->set_y(p[1]);
      t.mutable_position_mm()->set_z(p[2]);
    }
    if (columns->rot[0]) {
      t.mutable_rotation_deg()->set_x(r[0]);
      t.mutable_rotation_deg()->set_y(r[1]);
      t.mutable_rotation_deg()->set_z(r[2]);
    }
    file.labels.push_back(columns->label ? cells[*columns->label]
                                         : std::to_string(file.targets.size()));
  }
  if (!columns) {
    return absl::InvalidArgumentError(
        absl::StrCat(path, ": no header: the first line names the columns (q1..qN, ...)"));
  }
  if (file.targets.empty()) {
    return absl::InvalidArgumentError(absl::StrCat(path, ": no targets after the header"));
  }
  return file;
}

std::string Num(double v) { return absl::StrFormat("%.6f", v); }

absl::Status WriteResultsCsv(const std::string& path, const TargetsFile& file,
                             const v1::CompensateResponse& r) {
  std::ofstream out(path);
  if (!out) return absl::InternalError(absl::StrCat("cannot write ", path));
  const int n = r.results_size() > 0 ? r.results(0).corrected_joints_deg_size() : 0;
  out << "target";
  for (int j = 1; j <= n; ++j) out << ",q" << j << "_deg";
  out << ",residual_mm,reachable,x_mm,y_mm,z_mm,rx_deg,ry_deg,rz_deg\n";
  for (const v1::TargetCompensation& t : r.results()) {
    const size_t i = static_cast<size_t>(t.target() - 1);
    out << (i < file.labels.size() ? file.labels[i] : std::to_string(t.target()));
    for (double q : t.corrected_joints_deg()) out << "," << Num(q);
    out << "," << Num(t.residual_mm()) << "," << (t.reachable() ? "true" : "false");
    for (double v : {t.filtered_position_mm().x(), t.filtered_position_mm().y(),
                     t.filtered_position_mm().z(), t.filtered_rotation_deg().x(),
                     t.filtered_rotation_deg().y(), t.filtered_rotation_deg().z()}) {
      out << "," << Num(v);
    }
    out << "\n";
  }
  out.close();
  if (!out) return absl::InternalError(absl::StrCat("cannot write ", path));
  return absl::OkStatus();
}

void PrintResultsTable(const TargetsFile& file, const v1::CompensateResponse& r) {
  Table table({"target", "reachable", "residual_mm", "max_correction_deg", "corrected_joints_deg",
               "reason"});
  for (const v1::TargetCompensation& t : r.results()) {
    double largest = 0;
    std::vector<std::string> qs;
    for (int j = 0; j < t.corrected_joints_deg_size(); ++j) {
      largest = std::max(largest, std::abs(t.corrected_joints_deg(j) - t.nominal_joints_deg(j)));
      qs.push_back(Fixed(t.corrected_joints_deg(j), 4));
    }
    const size_t i = static_cast<size_t>(t.target() - 1);
    table.AddRow({i < file.labels.size() ? file.labels[i] : std::to_string(t.target()),
                  t.reachable() ? "yes" : "no", Fixed(t.residual_mm(), 6), Fixed(largest, 4),
                  absl::StrJoin(qs, " "), t.reason()});
  }
  table.Print(std::cout);
}

int Compensate(Client& c, const CompensateOptions& a, const Context& ctx) {
  absl::StatusOr<TargetsFile> file = ReadTargets(a.targets);
  if (!file.ok()) return Fail(file.status());
  v1::CompensateRequest req;
  if (!a.job.empty()) {
    req.set_job_id(a.job);
  } else {
    absl::StatusOr<std::string> text = calib::base::ReadFileToString(a.model, "model file");
    if (!text.ok()) return Fail(text.status());
    req.set_model_text(*text);
    if (!a.nominal.empty()) {
      if (std::filesystem::is_regular_file(a.nominal)) {
        absl::StatusOr<std::string> nominal =
            calib::base::ReadFileToString(a.nominal, "nominal model file");
        if (!nominal.ok()) return Fail(nominal.status());
        req.set_nominal_model_text(*nominal);
      } else {
        req.set_nominal_robot_model(a.nominal);
      }
    }
  }
  for (const v1::CompensationTarget& t : file->targets) *req.add_targets() = t;
  v1::CompensationOptions* o = req.mutable_options();
  o->set_max_iterations(a.max_iterations);
  o->set_residual_limit_mm(a.residual_limit_mm);
  o->set_residual_limit_deg(a.residual_limit_deg);
  o->set_max_correction_deg(a.max_correction_deg);
  if (a.alignment == "none") o->set_alignment(v1::CompensationOptions::FRAME_ALIGNMENT_NONE);
  if (a.alignment == "rigid-fit") {
    o->set_alignment(v1::CompensationOptions::FRAME_ALIGNMENT_RIGID_FIT);
  }

  absl::StatusOr<v1::CompensateResponse> r = c.Compensate(req);
  if (!r.ok()) return Fail(r.status());
  if (!a.out.empty()) {
    if (absl::Status s = WriteResultsCsv(a.out, *file, *r); !s.ok()) return Fail(s);
  }
  if (a.json) {
    PrintJson(ProtoJson(*r));
  } else if (a.out.empty()) {
    PrintResultsTable(*file, *r);
  }
  int unreachable = 0;
  for (const v1::TargetCompensation& t : r->results()) unreachable += t.reachable() ? 0 : 1;
  if (!ctx.quiet) {
    std::cerr << absl::StrFormat(
        "%d targets, %d reachable, %d not (nominal %s, calibrated %s; frame fit rms %.4f mm)%s\n",
        r->results_size(), r->results_size() - unreachable, unreachable, r->nominal_model_name(),
        r->calibrated_model_name(), r->frame_fit_rms_mm(),
        a.out.empty() ? "" : absl::StrCat("; wrote ", a.out));
  }
  return kExitOk;
}

}  // namespace

void AddCompensateCommand(CLI::App& app, Context& ctx) {
  auto a = std::make_shared<CompensateOptions>();
  CLI::App* cmd = app.add_subcommand(
      "compensate", "corrected joints for targets from a calibrated model (docs/compensation.md)");
  auto* job = cmd->add_option("--job", a->job, "a SUCCEEDED calibration job: its models");
  auto* model = cmd->add_option("--model", a->model, "a calibrated model file (YAML or JSON)");
  job->excludes(model);
  cmd->add_option("--nominal", a->nominal,
                  "with --model: the nominal model, a robot name or a model file (default: the "
                  "registered model named in the model file)")
      ->needs(model);
  cmd->add_option("--targets", a->targets,
                  "CSV: q1..qN (nominal joints) or x_mm,y_mm,z_mm[,rx_deg,ry_deg,rz_deg] with "
                  "seed joints q1..qN; optional target column")
      ->required();
  cmd->add_option("-o,--output", a->out,
                  "write CSV: target,q1_deg..qN_deg,residual_mm,reachable,x_mm,y_mm,z_mm,"
                  "rx_deg,ry_deg,rz_deg");
  cmd->add_flag("--json", a->json, "print the whole response as JSON");
  cmd->add_option("--max-iterations", a->max_iterations, "Newton iterations per solve (100)");
  cmd->add_option("--residual-limit-mm", a->residual_limit_mm,
                  "reachable: position residual at most this (0.01)");
  cmd->add_option("--residual-limit-deg", a->residual_limit_deg,
                  "reachable: orientation residual at most this (0.001)");
  cmd->add_option("--max-correction-deg", a->max_correction_deg,
                  "reachable: no joint corrected by more than this (10)");
  cmd->add_option("--alignment", a->alignment,
                  "how the calibrated base is tied to the nominal one (rigid-fit)")
      ->check(CLI::IsMember({"rigid-fit", "none"}));
  BindAction(cmd, ctx, [a, &ctx]() -> int {
    if (a->job.empty() && a->model.empty()) return UsageError("compensate: give --job or --model");
    absl::StatusOr<Client> client = ConnectClient(ctx);
    if (!client.ok()) return Fail(client.status());
    return Compensate(*client, *a, ctx);
  });
}

}  // namespace calibctl
