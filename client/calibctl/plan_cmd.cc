// calibctl plan: the poses to drive for a calibration session (PlanningService/PlanPoses,
// docs/planning.md), written as a dataset poses.csv with the scan column empty.
#include <cmath>
#include <cstdint>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_split.h"
#include "calib/dataset/dataset.h"
#include "service_common.h"

namespace calibctl {
namespace {

// The flags with a value of their own; the numeric ones are written straight into the
// request (`req`), unset = 0 = the server's documented default (docs/planning.md), so the
// defaults live in one place (calib::planning::PlanOptions).
struct PlanArgs {
  std::string robot = "rb5-850";
  std::string position;  // "x,y,z" mm
  std::string look_at;   // "x,y,z" mm
  std::string fov;       // "WxH" mm; empty: the server's default
  std::string out;
  bool json = false;
  v1::PlanPosesRequest req;
};

absl::Status ParseFov(const std::string& text, double* w, double* h) {
  const std::vector<std::string> parts = absl::StrSplit(text, absl::ByAnyChar("xX"));
  if (parts.size() != 2 || !absl::SimpleAtod(parts[0], w) || !absl::SimpleAtod(parts[1], h)) {
    return absl::InvalidArgumentError(
        absl::StrCat("--fov-mm: '", text, "' is not WIDTHxHEIGHT in mm (e.g. 450x350)"));
  }
  return absl::OkStatus();
}

std::string Number(double v) {
  if (!std::isfinite(v)) return v < 0 ? "-inf" : "inf";
  return absl::StrFormat("%.4g", v);
}

void PrintPlan(const v1::PlanPosesResponse& r) {
  const v1::RejectionCounts& rej = r.rejected();
  std::cout << absl::StrFormat(
      "planned %d poses from %d feasible of %d candidates (rejected: %d unreachable, %d joint "
      "limits, %d outside the volume, %d incidence, %d self-collision, %d too close)\n",
      r.poses_size(), r.num_feasible(), r.num_candidates(), rej.ik_failed(), rej.joint_limits(),
      rej.outside_volume(), rej.incidence(), rej.self_collision(), rej.too_close());
  std::cout << absl::StrFormat(
      "%d identifiable parameters; observability of the pair Jacobian "
      "(column-scaled), planned vs random feasible sets:\n",
      r.identifiable_parameters_size());
  Table idx({"index", "planned", absl::StrFormat("random (mean of %d)", r.num_random_sets())});
  const v1::ObservabilityIndices& c = r.chosen();
  const v1::ObservabilityIndices& m = r.random_mean();
  idx.AddRow({"O1 (Borm-Menq)", Number(c.o1()), Number(m.o1())});
  idx.AddRow({"O2 (min/max sigma)", Number(c.o2()), Number(m.o2())});
  idx.AddRow({"O3 (min sigma)", Number(c.o3()), Number(m.o3())});
  idx.AddRow({"O4 (noise amplification)", Number(c.o4()), Number(m.o4())});
  idx.AddRow({"log det(A^T A)", Number(c.log_det()), Number(m.log_det())});
  idx.Print(std::cout);
  std::cout << absl::StrFormat("predicted standard errors for apex noise %g mm per axis:\n",
                               r.apex_noise_mm());
  Table se({"parameter", "unit", "planned", "random"});
  for (const v1::PredictedStdError& e : r.predicted()) {
    se.AddRow({e.name(), e.unit(), Number(e.std_error()), Number(e.random_std_error())});
  }
  se.Print(std::cout);
}

int RunPlan(Client& client, const PlanArgs& a) {
  v1::PlanPosesRequest req = a.req;
  req.set_robot_name(a.robot);
  v1::ScannerGeometry* s = req.mutable_scanner();
  absl::StatusOr<v1::Vec3> pos = ParseVec3(a.position, "--scanner-position-mm");
  if (!pos.ok()) return UsageError(std::string(pos.status().message()));
  absl::StatusOr<v1::Vec3> look = ParseVec3(a.look_at, "--scanner-look-at-mm");
  if (!look.ok()) return UsageError(std::string(look.status().message()));
  if (!a.fov.empty()) {
    double w = 0, h = 0;
    if (absl::Status f = ParseFov(a.fov, &w, &h); !f.ok())
      return UsageError(std::string(f.message()));
    s->set_fov_width_mm(w);
    s->set_fov_height_mm(h);
  }
  *s->mutable_position_mm() = *pos;
  *s->mutable_look_at_mm() = *look;
  absl::StatusOr<v1::PlanPosesResponse> r = client.PlanPoses(req);
  if (!r.ok()) return Fail(r.status());
  if (!a.out.empty()) {
    calib::dataset::Dataset d;
    for (const v1::PlannedPose& p : r->poses()) {
      calib::dataset::Pose pose;
      pose.pose_id = p.pose_id();
      pose.joints_deg.assign(p.joints_deg().begin(), p.joints_deg().end());
      d.poses.push_back(std::move(pose));
    }
    if (absl::Status w_status = calib::dataset::WritePosesCsv(a.out, d); !w_status.ok()) {
      return Fail(w_status);
    }
  }
  if (a.json) {
    PrintJson(ProtoJson(*r));
  } else {
    PrintPlan(*r);
    if (!a.out.empty()) std::cout << "wrote " << a.out << "\n";
  }
  return kExitOk;
}

}  // namespace

void AddPlanCommand(CLI::App& app, Context& ctx) {
  auto a = std::make_shared<PlanArgs>();
  CLI::App* cmd = app.add_subcommand(
      "plan", "plan the poses of a calibration session (D-optimal, feasible for the scanner)");
  cmd->add_option("--robot", a->robot, "robot model name (default rb5-850)");
  cmd->add_option("--scanner-position-mm", a->position, "scanner position x,y,z (base frame)")
      ->required();
  cmd->add_option("--scanner-look-at-mm", a->look_at, "a point on the optical axis x,y,z")
      ->required();
  v1::ScannerGeometry* scanner = a->req.mutable_scanner();
  v1::PlanOptions* o = a->req.mutable_options();
  using S = v1::ScannerGeometry;
  using P = v1::PlanOptions;
  AddField(cmd, "--working-distance-mm", scanner, &S::set_working_distance_mm, "default 700");
  cmd->add_option("--fov-mm", a->fov,
                  "field of view WIDTHxHEIGHT at the working distance, default 450x350");
  AddField(cmd, "--depth-mm", scanner, &S::set_depth_mm,
           "depth of the measurement volume, default 200");
  AddField(cmd, "--max-incidence-deg", o, &P::set_max_incidence_deg,
           "most oblique view of a jig face, default 60");
  AddField(cmd, "--poses", o, &P::set_num_poses, "number of poses to plan")->required();
  AddField(cmd, "--candidates", o, &P::set_num_candidates, "candidate poses to draw, default 5000");
  AddField(cmd, "--min-spacing-deg", o, &P::set_min_joint_spacing_deg,
           "least joint-space distance between poses (max over joints), default 5");
  AddField(cmd, "--apex-noise-mm", o, &P::set_apex_noise_mm,
           "apex noise per axis for the predicted std errors, default 0.02");
  AddField(cmd, "--random-sets", o, &P::set_num_random_sets,
           "random sets to compare with, default 20");
  AddField(cmd, "--seed", o, &P::set_seed, "default 1");
  cmd->add_option("-o,--out", a->out, "write the poses as a dataset poses.csv (scan column empty)");
  cmd->add_flag("--json", a->json, "print the response as JSON");
  BindConnected(cmd, ctx, [a](Client& c) { return RunPlan(c, *a); });
}

}  // namespace calibctl
