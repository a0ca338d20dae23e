// calibctl verify --session ID (--job JOB | --model FILE | --robot NAME) [thresholds]
// [--json]: a model against a session's accepted captures (CalibrationService/Verify;
// docs/verification.md, docs/cli.md). Exit 0 when every threshold passes, 3 when one fails.
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "calib/base/file.h"
#include "service_common.h"

namespace calibctl {
namespace {

struct VerifyArgs {
  std::string session;
  std::string job;
  std::string model;  // a model file
  std::string robot;  // a registered robot model
  bool json = false;
  v1::VerifyOptions options;  // the flags write into it; unset = 0 = the server's default
};

// The report of one model as tables: the figures, the repeated poses, the checks.
void PrintVerificationTables(const std::string& title, const v1::VerificationReport& r) {
  std::cout << title << ": " << r.model_name() << " (" << r.capture_count() << " captures at "
            << r.pose_count() << " poses)\n";
  Table figures({"figure", "count", "rms_mm", "mean_mm", "max_mm"});
  for (const auto& [name, s] :
       {std::pair{"distance errors", &r.distance_errors()},
        std::pair{"position errors (after rigid fit)", &r.position_errors()}}) {
    figures.AddRow({name, std::to_string(s->count()), Fixed(s->rms_mm(), 4),
                    Fixed(s->mean_abs_mm(), 4), Fixed(s->max_abs_mm(), 4)});
  }
  figures.Print(std::cout);
  if (r.repeated_poses_size() > 0) {
    Table poses({"pose", "n", "mean_l_mm", "std_l_mm", "rp_mm", "ap_mm"});
    for (const v1::RepeatedPoseStats& p : r.repeated_poses()) {
      poses.AddRow({absl::StrJoin(p.pose_ids(), ","), std::to_string(p.pose_ids_size()),
                    Fixed(p.mean_distance_mm(), 4), Fixed(p.std_distance_mm(), 4),
                    Fixed(p.rp_mm(), 4), Fixed(p.ap_mm(), 4)});
    }
    poses.Print(std::cout);
    std::cout << absl::StrFormat("max RP %.4f mm, max AP %.4f mm over %d repeated poses\n",
                                 r.max_rp_mm(), r.max_ap_mm(), r.repeated_poses_size());
  } else {
    std::cout << "no repeated poses: no RP / AP\n";
  }
  if (r.checks_size() > 0) {
    Table checks({"check", "value_mm", "threshold_mm", "verdict"});
    for (const v1::ThresholdCheck& c : r.checks()) {
      checks.AddRow({c.name(), Fixed(c.value_mm(), 4), Fixed(c.threshold_mm(), 4),
                     c.passed() ? "PASS" : "FAIL"});
    }
    checks.Print(std::cout);
  }
}

int RunVerify(Client& c, const VerifyArgs& a, const Context& ctx) {
  v1::VerifyRequest req;
  req.set_session_id(a.session);
  if (!a.job.empty()) {
    req.set_job_id(a.job);
  } else if (!a.model.empty()) {
    absl::StatusOr<std::string> text = calib::base::ReadFileToString(a.model, "model file");
    if (!text.ok()) return Fail(text.status());
    req.set_model_text(*text);
  } else {
    req.set_robot_model(a.robot);
  }
  *req.mutable_options() = a.options;

  absl::StatusOr<v1::VerifyResponse> r = c.Verify(req);
  if (!r.ok()) return Fail(r.status());
  if (a.json) {
    PrintJson(ProtoJson(*r));
  } else {
    if (r->has_nominal()) {
      PrintVerificationTables("nominal (for comparison)", r->nominal());
      std::cout << "\n";
    }
    PrintVerificationTables(a.job.empty() ? "model" : "calibrated", r->report());
    std::cout << (r->report().checks_size() == 0 ? "no thresholds set"
                                                 : (r->passed() ? "PASS" : "FAIL"))
              << "\n";
  }
  if (!ctx.quiet && !r->passed()) {
    std::vector<std::string> failed;
    for (const v1::ThresholdCheck& ch : r->report().checks()) {
      if (!ch.passed()) {
        failed.push_back(
            absl::StrFormat("%s %.4f > %.4f", ch.name(), ch.value_mm(), ch.threshold_mm()));
      }
    }
    std::cerr << "calibctl: verification failed: " << absl::StrJoin(failed, "; ") << "\n";
  }
  return r->passed() ? kExitOk : kExitThresholdFailed;
}

}  // namespace

void AddVerifyCommand(CLI::App& app, Context& ctx) {
  auto a = std::make_shared<VerifyArgs>();
  CLI::App* cmd = app.add_subcommand(
      "verify",
      "a model against a session's captures: distance errors, ISO 9283 RP / AP of repeated "
      "poses, pass/fail (exit 3 on a failed threshold; docs/verification.md)");
  cmd->add_option("-s,--session", a->session, "the session whose accepted captures are used")
      ->required();
  auto* job = cmd->add_option("--job", a->job, "a SUCCEEDED calibration job: its calibrated model");
  auto* model = cmd->add_option("--model", a->model, "a model file (YAML or JSON)");
  auto* robot = cmd->add_option("--robot", a->robot, "a registered robot model or preset");
  job->excludes(model)->excludes(robot);
  model->excludes(robot);
  v1::VerifyOptions* o = &a->options;
  using O = v1::VerifyOptions;
  AddField(cmd, "--max-rp-mm", o, &O::set_max_rp_mm,
           "threshold on the largest RP (0: not checked)");
  AddField(cmd, "--max-ap-mm", o, &O::set_max_ap_mm,
           "threshold on the largest AP (0: not checked)");
  AddField(cmd, "--max-distance-error-mm", o, &O::set_max_distance_error_mm,
           "threshold on the largest distance error (0: not checked)");
  AddField(cmd, "--max-distance-error-rms-mm", o, &O::set_max_distance_error_rms_mm,
           "threshold on the distance errors' RMS (0: not checked)");
  AddField(cmd, "--same-pose-tolerance-deg", o, &O::set_same_pose_tolerance_deg,
           "captures whose joints all differ by at most this are one pose (0.001)");
  cmd->add_flag("--json", a->json, "print the whole response as JSON");
  BindAction(cmd, ctx, [a, &ctx]() -> int {
    if (a->job.empty() && a->model.empty() && a->robot.empty()) {
      return UsageError("verify: give --job, --model or --robot");
    }
    absl::StatusOr<Client> client = ConnectClient(ctx);
    if (!client.ok()) return Fail(client.status());
    return RunVerify(*client, *a, ctx);
  });
}

}  // namespace calibctl
