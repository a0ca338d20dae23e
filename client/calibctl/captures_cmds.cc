// calibctl captures upload | add-point | list | get | delete: the captures (one pose each)
// of a session.
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_split.h"
#include "service_common.h"

namespace calibctl {
namespace {

struct CapturesOptions {
  bool json = false;
  std::string session;
  int pose = -1;
  std::string joints;  // upload, add-point: "q1,q2,..." in degrees
  std::string apex;    // add-point: "x,y,z" in mm
  std::string file;    // upload: the scan file
};

// Comma- (or space-) separated numbers; InvalidArgument naming `what` for a bad or empty
// list, or one without `expected` values (0 = any number).
absl::StatusOr<std::vector<double>> ParseList(const std::string& text, const char* what,
                                              std::size_t expected = 0) {
  std::vector<double> values;
  for (absl::string_view part : absl::StrSplit(text, absl::ByAnyChar(", "), absl::SkipEmpty())) {
    double v = 0;
    if (!absl::SimpleAtod(part, &v)) {
      return absl::InvalidArgumentError(
          absl::StrCat(what, ": '", part, "' is not a number (give comma-separated values)"));
    }
    values.push_back(v);
  }
  if (values.empty()) return absl::InvalidArgumentError(absl::StrCat(what, " is empty"));
  if (expected != 0 && values.size() != expected) {
    return absl::InvalidArgumentError(
        absl::StrCat(what, " has ", values.size(), " values, ", expected, " expected"));
  }
  return values;
}

void PrintCaptures(const std::vector<v1::Capture>& captures) {
  Table t({"pose", "state", "source", "points", "apex_mm", "rms_mm", "ms", "reason"});
  for (const auto& c : captures) {
    const bool scan = c.source() == v1::CAPTURE_SOURCE_SCAN;
    const bool accepted = c.state() == v1::CAPTURE_STATE_ACCEPTED;
    t.AddRow({std::to_string(c.pose_id()), calib::client::CaptureStateName(c.state()),
              scan ? "scan" : "measured", std::to_string(c.point_count()),
              accepted ? Vec3Text(c.apex_mm()) : "-",
              scan && c.has_feature() && accepted ? Fixed(c.feature().rms_residual_mm(), 4) : "-",
              scan && c.has_feature() ? Fixed(c.feature().estimate_ms(), 1) : "-",
              c.rejection_reason()});
  }
  t.Print(std::cout);
}

// The capture table, then the joints, the other markers and (for a scan) the feature
// figures.
void PrintCaptureDetails(const v1::Capture& cap) {
  PrintCaptures({cap});
  std::cout << "joints_deg";
  for (double q : cap.joints_deg()) std::cout << " " << Fixed(q, 4);
  std::cout << "\n";
  for (const v1::MarkerPoint& m : cap.markers()) {
    std::cout << "marker " << m.marker() << " position_mm " << Vec3Text(m.position_mm(), 4)
              << "\n";
  }
  if (!cap.has_feature()) return;
  const v1::FeatureResult& f = cap.feature();
  std::cout << "apex_mm " << Vec3Text(f.apex_mm(), 4) << "\n";
  for (int i = 0; i < f.face_normals_size(); ++i) {
    std::cout << absl::StrFormat("face %d normal %s points %d rms %.4f mm\n", i,
                                 Vec3Text(f.face_normals(i), 6),
                                 i < f.faces_size() ? f.faces(i).point_count() : 0,
                                 i < f.faces_size() ? f.faces(i).rms_residual_mm() : 0.0);
  }
  std::cout << absl::StrFormat(
      "orthogonality error %.4f deg, condition %.3f, %d of %d points used, %.1f ms\n",
      f.orthogonality_error_deg(), f.condition_number(), f.points_used(), f.points_in(),
      f.estimate_ms());
}

int Upload(Client& c, const CapturesOptions& o) {
  absl::StatusOr<std::vector<double>> q = ParseList(o.joints, "--joints");
  if (!q.ok()) return UsageError(std::string(q.status().message()));
  absl::StatusOr<v1::Capture> cap = c.UploadCaptureFile(o.session, o.pose, *q, o.file);
  if (int rc = PrintOne(cap, o.json, MessageJson, PrintCaptures); rc != kExitOk) return rc;
  if (cap->state() != v1::CAPTURE_STATE_ACCEPTED) {
    return Fail(absl::FailedPreconditionError(
        absl::StrCat("pose ", cap->pose_id(), " stored but rejected: ", cap->rejection_reason(),
                     " (upload a new scan at this pose to replace it)")));
  }
  return kExitOk;
}

int AddPoint(Client& c, const CapturesOptions& o) {
  absl::StatusOr<std::vector<double>> q = ParseList(o.joints, "--joints");
  if (!q.ok()) return UsageError(std::string(q.status().message()));
  absl::StatusOr<std::vector<double>> p = ParseList(o.apex, "--apex-mm", 3);
  if (!p.ok()) return UsageError(std::string(p.status().message()));
  return PrintOne(c.AddMeasuredCapture(o.session, o.pose, *q, (*p)[0], (*p)[1], (*p)[2]), o.json,
                  MessageJson, PrintCaptures);
}

}  // namespace

void AddCapturesCommands(CLI::App& app, Context& ctx) {
  auto o = std::make_shared<CapturesOptions>();
  CLI::App* captures = app.add_subcommand("captures", "captures (one pose each) of a session");
  captures->require_subcommand(1);
  // A subcommand with the required -s/--session (and --pose with `pose_help`, unless null).
  auto add = [&](const char* name, const char* help, const char* pose_help) {
    CLI::App* cmd = captures->add_subcommand(name, help);
    cmd->add_option("-s,--session", o->session, "session id")->required();
    if (pose_help != nullptr) cmd->add_option("--pose", o->pose, pose_help)->required();
    return cmd;
  };
  const char* const kJointsHelp = "joint angles, degrees: q1,q2,...";

  CLI::App* up = add("upload", "upload one scan file of one pose", "pose id (>= 0)");
  up->add_option("--joints", o->joints, kJointsHelp)->required();
  up->add_option("FILE", o->file, "scan file (.ply, .pcd, .xyz)")->required();
  up->add_flag("--json", o->json, "print the capture as JSON");
  BindConnected(up, ctx, [o](Client& c) { return Upload(c, *o); });

  CLI::App* point = add("add-point", "add a pose with a measured apex", "pose id (>= 0)");
  point->add_option("--joints", o->joints, kJointsHelp)->required();
  point->add_option("--apex-mm", o->apex, "measured apex x,y,z (mm, scanner frame)")->required();
  point->add_flag("--json", o->json, "print the capture as JSON");
  BindConnected(point, ctx, [o](Client& c) { return AddPoint(c, *o); });

  CLI::App* list = add("list", "the captures of a session, by pose", nullptr);
  list->add_flag("--json", o->json, "print JSON");
  BindConnected(list, ctx, [o](Client& c) {
    return PrintList(c.ListCaptures(o->session), o->json, MessageJson, PrintCaptures);
  });

  CLI::App* get = add("get", "one capture with its feature result", "pose id");
  get->add_flag("--json", o->json, "print JSON");
  BindConnected(get, ctx, [o](Client& c) {
    return PrintOne(c.GetCapture(o->session, o->pose), o->json, MessageJson,
                    [](const std::vector<v1::Capture>& cap) { PrintCaptureDetails(cap[0]); });
  });

  CLI::App* del = add("delete", "delete one capture", "pose id");
  BindConnected(del, ctx, [o](Client& c) {
    if (absl::Status s = c.DeleteCapture(o->session, o->pose); !s.ok()) return Fail(s);
    std::cout << "deleted pose " << o->pose << " of " << o->session << "\n";
    return kExitOk;
  });
}

}  // namespace calibctl
