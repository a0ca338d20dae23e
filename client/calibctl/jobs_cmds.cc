// calibctl calibrate (submit, optionally wait), jobs list | get | watch | cancel, result
// JOB and report JOB: the calibration jobs of calibd, their results and reports.
#include <fstream>
#include <iostream>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/time/time.h"
#include "calib/base/file.h"
#include "calib/kinematics/dh_table.h"
#include "calib/kinematics/model_file.h"
#include "calib/urdf/urdf_export.h"
#include "job_output.h"
#include "service_common.h"

namespace calibctl {
namespace {

struct CalibrateOptions {
  std::string session;
  bool wait = false;
  bool json = false;
  std::string method;  // "" = the server's default, as for the other enums
  std::string pairs;
  std::string model;
  std::string loss;
  double loss_scale_mm = 0;
  double orientation_weight_mm_per_deg = 0;  // 0: the server default
  std::vector<std::string> pin;
  std::vector<std::string> freed;
  int k_folds = 0;
  double test_fraction = -1;  // < 0: unset (library default 0.2)
  std::vector<int> test_poses;
  std::vector<int> train_poses;
  int reference_pose = -1;
  std::uint64_t split_seed = 1;
  int max_iterations = 0;
  double deadline_s = 0;
  double wait_timeout_s = 3600;
  std::string truth;
  std::vector<std::string> marker_offsets;  // "x,y,z" mm, markers 1, 2, ...
};

struct JobsOptions {
  std::string session;  // list
  std::string id;       // get, watch, cancel
  bool json = false;
  double wait_timeout_s = 3600;  // watch
};

struct ResultOptions {
  std::string id;
  bool json = false;
  bool yaml = false;
  std::string model_out;
  std::string urdf_out;  // the calibrated model as URDF
  std::string dh_out;    // the calibrated model's D-H table (.yaml / .yml / .csv)
  std::string truth;
};

struct ReportOptions {
  std::string id;
  std::string out;  // "" = the server's file name in the current directory; "-" = stdout
  bool wait = false;
  double wait_timeout_s = 3600;
};

// The enum value named `name` in `table`; the unset value 0 (the server's default) for a
// name not in it (the empty string: the flag was not given).
template <typename Enum>
Enum FromName(const std::string& name, const std::vector<std::pair<std::string, Enum>>& table) {
  for (const auto& [n, value] : table) {
    if (n == name) return value;
  }
  return Enum{};
}

v1::SubmitCalibrationRequest CalibrationRequest(const CalibrateOptions& a) {
  v1::SubmitCalibrationRequest req;
  req.set_session_id(a.session);
  v1::CalibrationOptions* o = req.mutable_options();
  o->set_method(FromName<v1::Method>(
      a.method, {{"lm", v1::METHOD_LEVENBERG_MARQUARDT}, {"paper", v1::METHOD_PAPER}}));
  o->set_pairs(FromName<v1::PairMode>(
      a.pairs, {{"all", v1::PAIR_MODE_ALL_PAIRS}, {"reference", v1::PAIR_MODE_REFERENCE_POSE}}));
  o->set_model(
      FromName<v1::MeasurementModel>(a.model, {{"distance", v1::MEASUREMENT_MODEL_DISTANCE},
                                               {"position", v1::MEASUREMENT_MODEL_POSITION},
                                               {"pose", v1::MEASUREMENT_MODEL_POSE}}));
  o->set_orientation_weight_mm_per_deg(a.orientation_weight_mm_per_deg);
  o->set_loss(FromName<v1::Loss>(
      a.loss, {{"none", v1::LOSS_NONE}, {"huber", v1::LOSS_HUBER}, {"cauchy", v1::LOSS_CAUCHY}}));
  o->set_loss_scale_mm(a.loss_scale_mm);
  o->set_max_iterations(a.max_iterations);
  o->set_k_folds(a.k_folds);
  for (const auto& p : a.pin) o->add_pinned_parameters(p);
  for (const auto& p : a.freed) o->add_freed_parameters(p);
  v1::Split* split = req.mutable_split();
  if (a.test_fraction >= 0) split->set_test_fraction(a.test_fraction);
  split->mutable_test_pose_ids()->Add(a.test_poses.begin(), a.test_poses.end());
  split->mutable_train_pose_ids()->Add(a.train_poses.begin(), a.train_poses.end());
  if (a.reference_pose >= 0) split->set_reference_pose_id(a.reference_pose);
  split->set_seed(a.split_seed);
  req.set_deadline_seconds(a.deadline_s);
  return req;
}

int Calibrate(Client& c, const CalibrateOptions& a, const Context& ctx) {
  v1::SubmitCalibrationRequest request = CalibrationRequest(a);
  for (const std::string& text : a.marker_offsets) {
    absl::StatusOr<v1::Vec3> t = ParseVec3(text, "--marker-offset-mm");
    if (!t.ok()) return Fail(t.status());
    *request.mutable_options()->add_marker_offsets_mm() = *t;
  }
  absl::StatusOr<v1::Job> job = c.SubmitCalibration(request);
  if (!job.ok()) return Fail(job.status());
  if (!a.wait) {
    if (a.json) {
      PrintJson(JobJson(*job));
    } else {
      std::cout << job->job_id() << "\n";
    }
    return kExitOk;
  }
  if (!ctx.quiet) std::cerr << "submitted job " << job->job_id() << "\n";
  calib::client::WaitOptions wait;
  wait.timeout = absl::Seconds(a.wait_timeout_s);
  absl::StatusOr<v1::Job> done = c.Wait(job->job_id(), ProgressPrinter(ctx.quiet), wait);
  if (!done.ok()) return Fail(done.status());
  if (a.json) {
    PrintJson(JobJson(*done));
  } else if (done->state() == v1::JOB_STATE_SUCCEEDED) {
    std::cout << "job " << done->job_id() << " succeeded\n\n";
    if (int rc = PrintResultTables(done->result(), std::cout, a.truth); rc != kExitOk) return rc;
  }
  return JobExit(*done);
}

int Result(Client& c, const ResultOptions& a) {
  absl::StatusOr<v1::CalibrationResult> r = c.GetResult(a.id);
  if (!r.ok()) return Fail(r.status());
  if (!a.model_out.empty()) {
    const absl::Status written =
        calib::base::WriteStringToFile(a.model_out, r->calibrated_model_text());
    if (!written.ok()) return Fail(written);
    std::cerr << "wrote calibrated model to " << a.model_out << "\n";
  }
  if (!a.urdf_out.empty() || !a.dh_out.empty()) {
    absl::StatusOr<calib::kinematics::RobotModel> model =
        calib::kinematics::ParseModelYaml(r->calibrated_model_text());
    if (!model.ok()) {
      return Fail(absl::DataLossError(
          absl::StrCat("the job's calibrated model does not parse: ", model.status().message())));
    }
    if (!a.urdf_out.empty()) {
      if (absl::Status s = calib::urdf::SaveUrdf(a.urdf_out, *model); !s.ok()) return Fail(s);
      std::cerr << "wrote calibrated model as URDF to " << a.urdf_out << "\n";
    }
    if (!a.dh_out.empty()) {
      if (absl::Status s = calib::kinematics::SaveDhTable(a.dh_out, *model); !s.ok()) {
        return Fail(s);
      }
      std::cerr << "wrote calibrated D-H table to " << a.dh_out << "\n";
    }
  }
  if (a.json) {
    PrintJson(ResultJson(*r));
  } else if (a.yaml) {
    std::cout << JsonToYaml(ResultJson(*r));
  } else {
    return PrintResultTables(*r, std::cout, a.truth);
  }
  return kExitOk;
}

// Writes the job's HTML report to a.out (or the suggested file name) and prints the path.
int Report(Client& c, const ReportOptions& a, const Context& ctx) {
  if (a.wait) {
    calib::client::WaitOptions wait;
    wait.timeout = absl::Seconds(a.wait_timeout_s);
    absl::StatusOr<v1::Job> done = c.Wait(a.id, ProgressPrinter(ctx.quiet), wait);
    if (!done.ok()) return Fail(done.status());
  }
  absl::StatusOr<v1::JobReport> report = c.GetReport(a.id);
  if (!report.ok()) return Fail(report.status());
  if (a.out == "-") {
    std::cout << report->content();
    return kExitOk;
  }
  const std::string path = a.out.empty() ? report->file_name() : a.out;
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << report->content();
  out.close();
  if (!out) {
    return Fail(absl::InvalidArgumentError(absl::StrCat("cannot write the report to '", path,
                                                        "': check the directory exists and is "
                                                        "writable (or use -o PATH)")));
  }
  std::cout << path << "\n";
  return kExitOk;
}

void AddCalibrateCommand(CLI::App& app, Context& ctx) {
  auto a = std::make_shared<CalibrateOptions>();
  CLI::App* cal = app.add_subcommand("calibrate", "submit a calibration job; prints the job id");
  cal->add_option("-s,--session", a->session, "session id")->required();
  cal->add_flag("--wait", a->wait, "watch the job with progress until done, print the result");
  cal->add_flag("--json", a->json, "with --wait: print the finished job (whole result) as JSON");
  cal->add_option("--method", a->method, "lm (default) | paper")
      ->check(CLI::IsMember({"lm", "paper"}));
  cal->add_option("--pairs", a->pairs, "all (default) | reference")
      ->check(CLI::IsMember({"all", "reference"}));
  cal->add_option("--model", a->model,
                  "distance (default) | position | pose (positions and jig orientations)")
      ->check(CLI::IsMember({"distance", "position", "pose"}));
  cal->add_option("--orientation-weight-mm-per-deg", a->orientation_weight_mm_per_deg,
                  "--model pose: mm of position residual per degree of orientation residual "
                  "(0 = 1.0)")
      ->check(CLI::Range(0.0, 1000.0));
  cal->add_option("--loss", a->loss, "none (default) | huber | cauchy")
      ->check(CLI::IsMember({"none", "huber", "cauchy"}));
  cal->add_option("--loss-scale-mm", a->loss_scale_mm, "robust loss scale (0 = 0.1 mm)");
  cal->add_option("--pin", a->pin, "parameters kept at nominal, e.g. d1,tool_z")->delimiter(',');
  cal->add_option("--marker-offset-mm", a->marker_offsets,
                  "x,y,z: the nominal offset on the flange of marker 1, then (repeated) 2, ... "
                  "for captures with several markers (points.csv marker column); identified "
                  "as marker<m>_x|y|z");
  cal->add_option("--free", a->freed, "parameters identified anyway")->delimiter(',');
  cal->add_option("--k-folds", a->k_folds, "k-fold cross-validation too (0 = off)");
  cal->add_option("--test-fraction", a->test_fraction,
                  "held-out fraction of the poses (default 0.2; 0 = all train)")
      ->check(CLI::Range(0.0, 0.9));
  cal->add_option("--test-poses", a->test_poses, "explicit held-out pose ids")->delimiter(',');
  cal->add_option("--train-poses", a->train_poses, "explicit training pose ids")->delimiter(',');
  cal->add_option("--reference-pose", a->reference_pose, "reference pose id (default: smallest)");
  cal->add_option("--split-seed", a->split_seed, "seed of the random split")->capture_default_str();
  cal->add_option("--max-iterations", a->max_iterations, "solver iterations (0 = 50)");
  cal->add_option("--deadline-s", a->deadline_s, "time limit of the job (0 = server default)");
  cal->add_option("--wait-timeout-s", a->wait_timeout_s, "give up waiting after this long")
      ->capture_default_str();
  cal->add_option("--truth", a->truth,
                  "with --wait: a model file of the true arm (simulation) to compare with");
  BindConnected(cal, ctx, [a, &ctx](Client& c) { return Calibrate(c, *a, ctx); });
}

void AddJobsCommand(CLI::App& app, Context& ctx) {
  auto a = std::make_shared<JobsOptions>();
  CLI::App* jobs = app.add_subcommand("jobs", "calibration jobs");
  jobs->require_subcommand(1);

  CLI::App* list = jobs->add_subcommand("list", "jobs, newest first");
  list->add_option("-s,--session", a->session, "only this session's jobs");
  list->add_flag("--json", a->json, "print JSON");
  BindConnected(list, ctx, [a](Client& c) {
    return PrintList(c.ListJobs(a->session), a->json, JobJson, PrintJobs);
  });

  CLI::App* get = jobs->add_subcommand("get", "one job (exit 1 if it failed)");
  get->add_option("JOB", a->id, "job id")->required();
  get->add_flag("--json", a->json, "print JSON (with the whole result)");
  BindConnected(get, ctx, [a](Client& c) {
    absl::StatusOr<v1::Job> job = c.GetJob(a->id);
    if (int rc = PrintOne(job, a->json, JobJson, PrintJobs); rc != kExitOk) return rc;
    return job->done() ? JobExit(*job) : kExitOk;
  });

  CLI::App* watch = jobs->add_subcommand("watch", "follow a job's progress until it is done");
  watch->add_option("JOB", a->id, "job id")->required();
  watch->add_flag("--json", a->json, "print the finished job as JSON");
  watch->add_option("--wait-timeout-s", a->wait_timeout_s, "give up after this long")
      ->capture_default_str();
  BindConnected(watch, ctx, [a, &ctx](Client& c) {
    calib::client::WaitOptions wait;
    wait.timeout = absl::Seconds(a->wait_timeout_s);
    absl::StatusOr<v1::Job> done = c.Wait(a->id, ProgressPrinter(ctx.quiet), wait);
    if (int rc = PrintOne(done, a->json, JobJson, PrintJobs); rc != kExitOk) return rc;
    return JobExit(*done);
  });

  CLI::App* cancel = jobs->add_subcommand("cancel", "request cancellation of a job");
  cancel->add_option("JOB", a->id, "job id")->required();
  BindConnected(cancel, ctx, [a](Client& c) {
    return PrintOne(c.CancelJob(a->id), /*json=*/false, JobJson, PrintJobs);
  });
}

void AddResultCommand(CLI::App& app, Context& ctx) {
  auto a = std::make_shared<ResultOptions>();
  CLI::App* res = app.add_subcommand("result", "the result of a succeeded job");
  res->add_option("JOB", a->id, "job id")->required();
  auto* json = res->add_flag("--json", a->json, "the whole result as JSON");
  res->add_flag("--yaml", a->yaml, "the whole result as YAML")->excludes(json);
  res->add_option("--model-out", a->model_out, "write the calibrated model file here");
  res->add_option("--urdf-out", a->urdf_out, "write the calibrated model as a URDF here");
  res->add_option("--dh-out", a->dh_out,
                  "write the calibrated D-H table here (FILE.yaml or FILE.csv, by extension)")
      ->check([](const std::string& path) -> std::string {
        const std::string lower = absl::AsciiStrToLower(path);
        return absl::EndsWith(lower, ".csv") || absl::EndsWith(lower, ".yaml") ||
                       absl::EndsWith(lower, ".yml")
                   ? ""
                   : "the D-H table file must end in .yaml, .yml or .csv";
      });
  res->add_option("--truth", a->truth,
                  "a model file of the true arm (e.g. a simulated cell's truth/true_model.yaml)");
  BindConnected(res, ctx, [a](Client& c) { return Result(c, *a); });
}

void AddReportCommand(CLI::App& app, Context& ctx) {
  auto a = std::make_shared<ReportOptions>();
  CLI::App* rep = app.add_subcommand(
      "report", "write a done job's HTML report (one self-contained file); prints its path");
  rep->add_option("JOB", a->id, "job id")->required();
  rep->add_option("-o,--output", a->out,
                  "file to write (default: report-JOB.html here; - = stdout)");
  rep->add_flag("--wait", a->wait, "wait for the job to be done first (with progress)");
  rep->add_option("--wait-timeout-s", a->wait_timeout_s, "with --wait: give up after this long")
      ->capture_default_str();
  BindConnected(rep, ctx, [a, &ctx](Client& c) { return Report(c, *a, ctx); });
}

}  // namespace

void AddJobCommands(CLI::App& app, Context& ctx) {
  AddCalibrateCommand(app, ctx);
  AddJobsCommand(app, ctx);
  AddResultCommand(app, ctx);
  AddReportCommand(app, ctx);
}

}  // namespace calibctl
