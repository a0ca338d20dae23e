#include "job_output.h"

#include <algorithm>
#include <iostream>
#include <map>
#include <memory>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "calib/kinematics/model_file.h"
#include "calib/kinematics/robot_model.h"
#include "service_common.h"

namespace calibctl {

nlohmann::json ResultJson(const v1::CalibrationResult& result) {
  nlohmann::json j = ProtoJson(result);
  j.erase("result_json");
  return j;
}

nlohmann::json JobJson(const v1::Job& job) {
  nlohmann::json j = ProtoJson(job);
  if (job.has_result()) j["result"] = ResultJson(job.result());
  return j;
}

absl::StatusCode JobErrorCode(const v1::Job& job) {
  return job.has_error() ? static_cast<absl::StatusCode>(job.error().code())
                         : absl::StatusCode::kUnknown;
}

void PrintJobs(const std::vector<v1::Job>& jobs) {
  Table t({"job_id", "session_id", "state", "iteration", "rms_mm", "attempt", "created", "error"});
  for (const auto& j : jobs) {
    t.AddRow({j.job_id(), j.session_id(), calib::client::JobStateName(j.state()),
              std::to_string(j.progress().iteration()), Fixed(j.progress().rms_mm(), 4),
              std::to_string(j.attempt()), TimestampText(j.create_time()),
              j.has_error() ? absl::StrCat(absl::StatusCodeToString(JobErrorCode(j)), ": ",
                                           j.error().message())
                            : ""});
  }
  t.Print(std::cout);
}

int PrintResultTables(const v1::CalibrationResult& r, std::ostream& out,
                      const std::string& truth_model) {
  std::map<std::string, double> truth;
  if (!truth_model.empty()) {
    absl::StatusOr<calib::kinematics::RobotModel> model =
        calib::kinematics::LoadModelFile(truth_model);
    if (!model.ok()) return Fail(model.status());
    const int n = model->num_joints();
    for (int i = 0; i < calib::kinematics::NumParameters(n); ++i) {
      truth[calib::kinematics::ParameterName(i, n)] = calib::kinematics::GetParameter(*model, i);
    }
  }
  out << "Distance errors |d_measured - d_model| to the reference pose (mm), before and "
         "after calibration:\n";
  Table stats({"pose set", "distances", "before max", "before mean", "before rms", "after max",
               "after mean", "after rms", "max -%", "mean -%"});
  auto reduction = [](double before, double after) {
    return before > 0 ? Fixed(100.0 * (1.0 - after / before), 1) : std::string("-");
  };
  auto add = [&](const char* name, const v1::ErrorStats& before, const v1::ErrorStats& after) {
    if (before.count() == 0 && after.count() == 0) return;
    stats.AddRow({name, std::to_string(after.count()), Fixed(before.max_abs_mm(), 4),
                  Fixed(before.mean_abs_mm(), 4), Fixed(before.rms_mm(), 4),
                  Fixed(after.max_abs_mm(), 4), Fixed(after.mean_abs_mm(), 4),
                  Fixed(after.rms_mm(), 4), reduction(before.max_abs_mm(), after.max_abs_mm()),
                  reduction(before.mean_abs_mm(), after.mean_abs_mm())});
  };
  add("train", r.stats().train_before(), r.stats().train_after());
  add("test", r.stats().test_before(), r.stats().test_after());
  stats.Print(out);
  if (r.has_kfold() && r.kfold().k() >= 2) {
    out << absl::StrFormat("%d-fold cross-validation: test rms %.4f -> %.4f mm (std %.4f)\n",
                           r.kfold().k(), r.kfold().mean_test_rms_before_mm(),
                           r.kfold().mean_test_rms_after_mm(), r.kfold().std_test_rms_after_mm());
  }
  out << "\nParameters (identified ones first):\n";
  std::vector<std::string> header = {"name", "unit", "nominal", "identified", "delta", "std_error"};
  if (!truth.empty()) header.insert(header.end(), {"true", "error", "error/std"});
  header.push_back("status");
  Table params(header);
  std::vector<const v1::ParameterReport*> sorted;
  for (const auto& p : r.parameters()) sorted.push_back(&p);
  std::stable_sort(sorted.begin(), sorted.end(),
                   [](const auto* x, const auto* y) { return x->identified() > y->identified(); });
  for (const auto* p : sorted) {
    const int digits = p->unit() == "deg" ? 5 : 4;
    std::string status =
        p->identified() ? "identified" : absl::StrCat("fixed: ", p->fixed_reason());
    if (p->pinned()) status += " (pinned)";
    if (p->freed()) status += " (freed)";
    std::vector<std::string> row = {p->name(),
                                    p->unit(),
                                    Fixed(p->nominal(), digits),
                                    Fixed(p->value(), digits),
                                    Fixed(p->delta(), digits),
                                    p->identified() ? Fixed(p->std_error(), digits) : "-"};
    if (!truth.empty()) {
      auto t = truth.find(p->name());
      if (t == truth.end()) {
        row.insert(row.end(), {"?", "-", "-"});
      } else {
        const double err = p->value() - t->second;
        row.push_back(Fixed(t->second, digits));
        row.push_back(p->identified() ? Fixed(err, digits) : "-");
        row.push_back(p->identified() && p->std_error() > 0 ? Fixed(err / p->std_error(), 1) : "-");
      }
    }
    row.push_back(status);
    params.AddRow(row);
  }
  params.Print(out);
  if (!truth.empty()) {
    out << "(true: the model file given with --truth. A parameter kept at nominal because it is "
           "'dependent on X' has its true deviation absorbed by X: compare their combination, "
           "e.g. d6 + tool_z, not X alone.)\n";
  }
  const v1::Diagnostics& d = r.diagnostics();
  out << absl::StrFormat(
      "\n%s, %s pairs, %s model: %d of %d parameters identified (rank %d, condition %.3g); "
      "%s after %d iterations (%s); %d train / %d test poses, reference pose %d, noise "
      "sigma %.4f mm\n",
      r.method() == v1::METHOD_PAPER ? "paper method" : "Levenberg-Marquardt",
      r.pairs() == v1::PAIR_MODE_REFERENCE_POSE ? "reference-pose" : "all",
      r.model() == v1::MEASUREMENT_MODEL_POSITION ? "position"
      : r.model() == v1::MEASUREMENT_MODEL_POSE   ? "pose"
                                                  : "distance",
      d.num_identified(), d.num_parameters(), d.rank(), d.condition_number(),
      r.converged() ? "converged" : "NOT converged", r.iterations(), r.termination_reason(),
      d.num_train_poses(), d.num_test_poses(), d.reference_pose_id(), d.noise_sigma_mm());
  return kExitOk;
}

// Prints "state iteration/max rms" on stderr as the job progresses.
std::function<bool(const v1::JobProgress&)> ProgressPrinter(bool quiet) {
  if (quiet) return {};
  auto last = std::make_shared<std::string>();
  return [last](const v1::JobProgress& p) {
    std::string line = absl::StrFormat(
        "job %s: %s, iteration %d%s, rms %.4f mm", calib::client::JobStateName(p.state()),
        p.stage().empty() ? "-" : p.stage(), p.iteration(),
        p.max_iterations() > 0 ? absl::StrCat("/", p.max_iterations()) : "", p.rms_mm());
    if (line != *last) {
      std::cerr << line << "\n";
      *last = line;
    }
    return true;
  };
}

// Exit code and stderr message for a finished job.
int JobExit(const v1::Job& job) {
  if (job.state() == v1::JOB_STATE_SUCCEEDED) return kExitOk;
  const absl::Status status(
      JobErrorCode(job),
      absl::StrCat("job ", job.job_id(), " ", calib::client::JobStateName(job.state()), ": ",
                   job.error().message()));
  return Fail(status);
}

}  // namespace calibctl
