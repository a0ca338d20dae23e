// calibctl commands that talk to calibd: health, robots, sessions, captures, upload,
// calibrate, jobs, result.
#include "service_cmds.h"

#include <google/protobuf/util/json_util.h>

#include <algorithm>
#include <atomic>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <mutex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_split.h"
#include "absl/strings/strip.h"
#include "calib/client/client.h"
#include "calib/dataset/dataset.h"
#include "calib/kinematics/model_file.h"
#include "calib/kinematics/robot_model.h"
#include "commands.h"
#include "nlohmann/json.hpp"
#include "output.h"

namespace calibctl {

using calib::client::Client;
namespace v1 = calib::v1;

absl::StatusOr<Client> ConnectClient(const Context& ctx) {
  calib::client::ConnectionOptions options;
  options.call_timeout = absl::Seconds(ctx.timeout_s);
  options.connect_timeout = std::min(absl::Seconds(ctx.timeout_s), absl::Seconds(10));
  return Client::Connect(ctx.server, options);
}

nlohmann::json ProtoJson(const google::protobuf::Message& message) {
  google::protobuf::util::JsonPrintOptions options;
  options.preserve_proto_field_names = true;
  options.always_print_primitive_fields = true;
  std::string text;
  // MessageToJsonString fails only for messages with unresolvable Any fields (none here).
  (void)google::protobuf::util::MessageToJsonString(message, &text, options);
  nlohmann::json j = nlohmann::json::parse(text, nullptr, /*allow_exceptions=*/false);
  return j;
}

// The result as JSON: the message's fields, with `result_json` (the calibration
// library's own rendering, a string in the message) parsed into an object.
nlohmann::json ResultJson(const v1::CalibrationResult& result) {
  nlohmann::json j = ProtoJson(result);
  if (!result.result_json().empty()) {
    nlohmann::json lib = nlohmann::json::parse(result.result_json(), nullptr, false);
    if (!lib.is_discarded()) j["result_json"] = lib;
  }
  return j;
}

nlohmann::json JobJson(const v1::Job& job) {
  nlohmann::json j = ProtoJson(job);
  if (job.has_result()) j["result"] = ResultJson(job.result());
  return j;
}

void PrintJson(const nlohmann::json& j) { std::cout << j.dump(2) << "\n"; }

namespace {

std::string Timestamp(const google::protobuf::Timestamp& t) {
  if (t.seconds() == 0 && t.nanos() == 0) return "-";
  return absl::FormatTime("%Y-%m-%d %H:%M:%S", absl::FromUnixSeconds(t.seconds()),
                          absl::UTCTimeZone());
}

std::string Vec3Text(const v1::Vec3& v, int digits = 3) {
  return absl::StrCat(Fixed(v.x(), digits), " ", Fixed(v.y(), digits), " ", Fixed(v.z(), digits));
}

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

void PrintSessions(const std::vector<v1::Session>& sessions) {
  Table t({"session_id", "robot_model", "joints", "captures", "accepted", "created", "name"});
  for (const auto& s : sessions) {
    t.AddRow({s.session_id(), s.robot_model(), std::to_string(s.joint_count()),
              std::to_string(s.capture_count()), std::to_string(s.accepted_capture_count()),
              Timestamp(s.create_time()), s.display_name()});
  }
  t.Print(std::cout);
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

void PrintJobs(const std::vector<v1::Job>& jobs) {
  Table t({"job_id", "session_id", "state", "iteration", "rms_mm", "attempt", "created", "error"});
  for (const auto& j : jobs) {
    t.AddRow({j.job_id(), j.session_id(), calib::client::JobStateName(j.state()),
              std::to_string(j.progress().iteration()), Fixed(j.progress().rms_mm(), 4),
              std::to_string(j.attempt()), Timestamp(j.create_time()),
              j.has_error() ? absl::StrCat(absl::StatusCodeToString(
                                               static_cast<absl::StatusCode>(j.error().code())),
                                           ": ", j.error().message())
                            : ""});
  }
  t.Print(std::cout);
}

}  // namespace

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
      r.model() == v1::MEASUREMENT_MODEL_POSITION ? "position" : "distance", d.num_identified(),
      d.num_parameters(), d.rank(), d.condition_number(),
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
      job.has_error() ? static_cast<absl::StatusCode>(job.error().code())
                      : absl::StatusCode::kUnknown,
      absl::StrCat("job ", job.job_id(), " ", calib::client::JobStateName(job.state()), ": ",
                   job.error().message()));
  return Fail(status);
}

// --- upload DIR -------------------------------------------------------------------

absl::StatusOr<UploadSummary> UploadDataset(
    Client& client, const std::string& session_id,
    const std::vector<calib::dataset::CaptureSource>& dataset, int parallel, bool progress) {
  UploadSummary summary;
  summary.total = dataset.size();
  ProgressBar bar(dataset.size(), progress);
  std::mutex mu;
  std::atomic<std::size_t> next{0};
  std::size_t done = 0;
  absl::Status first_error = absl::OkStatus();
  auto worker = [&] {
    while (true) {
      const std::size_t i = next.fetch_add(1);
      if (i >= dataset.size()) return;
      {
        std::lock_guard<std::mutex> lock(mu);
        if (!first_error.ok()) return;
      }
      const calib::dataset::CaptureSource& pose = dataset[i];
      absl::StatusOr<v1::Capture> capture =
          pose.apex_mm.has_value()
              ? client.AddMeasuredCapture(session_id, pose.pose_id, pose.joints_deg,
                                          pose.apex_mm->x(), pose.apex_mm->y(), pose.apex_mm->z())
              : client.UploadCaptureFile(session_id, pose.pose_id, pose.joints_deg, pose.scan_path);
      std::lock_guard<std::mutex> lock(mu);
      ++done;
      if (!capture.ok()) {
        if (first_error.ok()) {
          first_error = absl::Status(capture.status().code(),
                                     absl::StrCat("pose ", pose.pose_id, " (",
                                                  pose.apex_mm ? "points.csv" : pose.scan_path,
                                                  "): ", capture.status().message()));
        }
        return;
      }
      summary.point_count += static_cast<std::size_t>(capture->point_count());
      if (capture->state() == v1::CAPTURE_STATE_ACCEPTED) {
        ++summary.accepted;
      } else {
        summary.rejected.push_back(*capture);
      }
      bar.Update(done, absl::StrCat("pose ", pose.pose_id, " ",
                                    calib::client::CaptureStateName(capture->state())));
    }
  };
  const auto t0 = absl::Now();
  std::vector<std::thread> threads;
  for (int t = 0; t < std::max(1, parallel); ++t) threads.emplace_back(worker);
  for (auto& t : threads) t.join();
  bar.Finish();
  summary.seconds = absl::ToDoubleSeconds(absl::Now() - t0);
  if (!first_error.ok()) return first_error;
  std::sort(summary.rejected.begin(), summary.rejected.end(),
            [](const auto& a, const auto& b) { return a.pose_id() < b.pose_id(); });
  return summary;
}

void PrintUploadSummary(const std::string& session_id, const UploadSummary& s, std::ostream& out) {
  out << absl::StrFormat(
      "session %s: %d captures uploaded in %.1f s (%d points): %d accepted, %d rejected\n",
      session_id, s.total, s.seconds, s.point_count, s.accepted, s.rejected.size());
  if (!s.rejected.empty()) {
    out << "rejected scans:\n";
    Table t({"pose", "points", "reason"});
    for (const auto& c : s.rejected) {
      t.AddRow(
          {std::to_string(c.pose_id()), std::to_string(c.point_count()), c.rejection_reason()});
    }
    t.Print(out);
  }
}

// --- registration -------------------------------------------------------------------

namespace {

struct Args {
  bool json = false;
  bool yaml = false;
  bool wait = false;
  std::string session;
  std::string robot = "rb5-850";
  std::string name;
  double leg_length_mm = 0;
  std::string id;
  int pose = -1;
  std::string joints;
  std::string apex;
  std::string file;
  std::string model_out;
  std::string service = "";
  int parallel = 2;
  bool use_points = false;
  // calibrate
  std::string method;
  std::string pairs;
  std::string model;
  std::string loss;
  double loss_scale_mm = 0;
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
};

// Wraps a command body: connects, runs, maps errors to exit codes.
template <typename Body>
void Bind(CLI::App* cmd, Context& ctx, Body body) {
  cmd->callback([cmd, &ctx, body] {
    (void)cmd;
    ctx.action = [&ctx, body]() -> int {
      absl::StatusOr<Client> client = ConnectClient(ctx);
      if (!client.ok()) return Fail(client.status());
      return body(*client);
    };
  });
}

}  // namespace

void AddServiceCommands(CLI::App& app, Context& ctx) {
  auto a = std::make_shared<Args>();

  // health
  {
    CLI::App* cmd = app.add_subcommand("health", "exit 0 when calibd reports SERVING");
    cmd->add_option("--service", a->service,
                    "health service name ('' = whole server, or calib.v1.CalibrationService)");
    Bind(cmd, ctx, [a](Client& c) {
      absl::StatusOr<calib::client::HealthState> s = c.CheckHealth(a->service);
      if (!s.ok()) return Fail(s.status());
      std::cout << calib::client::HealthStateName(*s) << "\n";
      return *s == calib::client::HealthState::kServing ? kExitOk : kExitError;
    });
  }

  // robots [get NAME | register FILE]
  {
    CLI::App* robots = app.add_subcommand("robots", "list robot models (or get / register one)");
    robots->add_flag("--json", a->json, "print JSON");
    CLI::App* get = robots->add_subcommand("get", "one robot model with its parameters");
    get->add_option("NAME", a->id, "model name, e.g. rb5-850")->required();
    get->add_flag("--json", a->json, "print JSON");
    CLI::App* reg = robots->add_subcommand("register", "register a custom model from a model file");
    reg->add_option("FILE", a->file, "model file (calib::kinematics format)")->required();
    reg->add_option("--name", a->name, "name to register it under (default: from the file)");
    reg->add_flag("--json", a->json, "print JSON");
    Bind(get, ctx, [a](Client& c) {
      absl::StatusOr<v1::RobotModel> m = c.GetRobotModel(a->id);
      if (!m.ok()) return Fail(m.status());
      if (a->json) {
        PrintJson(ProtoJson(*m));
        return kExitOk;
      }
      std::cout << absl::StrFormat("%s (%s, %d joints) %s\n", m->name(),
                                   m->builtin() ? "built-in" : "custom", m->joint_count(),
                                   m->description());
      Table t({"link", "a_mm", "alpha_deg", "d_mm", "theta_offset_deg", "beta_deg"});
      for (int i = 0; i < m->links_size(); ++i) {
        const auto& l = m->links(i);
        t.AddRow({std::to_string(i + 1), Fixed(l.a_mm(), 3), Fixed(l.alpha_deg(), 3),
                  Fixed(l.d_mm(), 3), Fixed(l.theta_offset_deg(), 3), Fixed(l.beta_deg(), 3)});
      }
      t.Print(std::cout);
      std::cout << "tool_offset_mm " << Vec3Text(m->tool_offset_mm()) << "\n";
      return kExitOk;
    });
    Bind(reg, ctx, [a](Client& c) {
      std::ifstream in(a->file);
      if (!in) return Fail(absl::NotFoundError(absl::StrCat("cannot open model file ", a->file)));
      std::stringstream text;
      text << in.rdbuf();
      absl::StatusOr<v1::RobotModel> m = c.CreateRobotModel(text.str(), a->name);
      if (!m.ok()) return Fail(m.status());
      if (a->json) {
        PrintJson(ProtoJson(*m));
      } else {
        std::cout << m->name() << "\n";
      }
      return kExitOk;
    });
    robots->callback([robots, &ctx, a] {
      if (ctx.action) return;  // a sub-subcommand was chosen
      (void)robots;
      ctx.action = [&ctx, a]() -> int {
        absl::StatusOr<Client> client = ConnectClient(ctx);
        if (!client.ok()) return Fail(client.status());
        absl::StatusOr<std::vector<v1::RobotModel>> models = client->ListRobotModels();
        if (!models.ok()) return Fail(models.status());
        if (a->json) {
          nlohmann::json j = nlohmann::json::array();
          for (const auto& m : *models) j.push_back(ProtoJson(m));
          PrintJson(j);
          return kExitOk;
        }
        Table t({"name", "kind", "joints", "description"});
        for (const auto& m : *models) {
          t.AddRow({m.name(), m.builtin() ? "built-in" : "custom", std::to_string(m.joint_count()),
                    m.description()});
        }
        t.Print(std::cout);
        return kExitOk;
      };
    });
  }

  // sessions create|list|get|delete
  {
    CLI::App* sessions = app.add_subcommand("sessions", "calibration sessions");
    sessions->require_subcommand(1);
    CLI::App* create = sessions->add_subcommand("create", "create a session; prints its id");
    create->add_option("--robot", a->robot, "robot model name")->capture_default_str();
    create->add_option("--name", a->name, "display name");
    create->add_option("--leg-length-mm", a->leg_length_mm, "jig edge length (0 = 50 mm)");
    create->add_flag("--json", a->json, "print the session as JSON");
    Bind(create, ctx, [a](Client& c) {
      absl::StatusOr<v1::Session> s = c.CreateSession(a->robot, a->name, a->leg_length_mm);
      if (!s.ok()) return Fail(s.status());
      if (a->json) {
        PrintJson(ProtoJson(*s));
      } else {
        std::cout << s->session_id() << "\n";
      }
      return kExitOk;
    });
    CLI::App* list = sessions->add_subcommand("list", "list sessions, newest first");
    list->add_flag("--json", a->json, "print JSON");
    Bind(list, ctx, [a](Client& c) {
      absl::StatusOr<std::vector<v1::Session>> s = c.ListSessions();
      if (!s.ok()) return Fail(s.status());
      if (a->json) {
        nlohmann::json j = nlohmann::json::array();
        for (const auto& x : *s) j.push_back(ProtoJson(x));
        PrintJson(j);
      } else {
        PrintSessions(*s);
      }
      return kExitOk;
    });
    CLI::App* get = sessions->add_subcommand("get", "one session");
    get->add_option("SESSION", a->id, "session id")->required();
    get->add_flag("--json", a->json, "print JSON");
    Bind(get, ctx, [a](Client& c) {
      absl::StatusOr<v1::Session> s = c.GetSession(a->id);
      if (!s.ok()) return Fail(s.status());
      if (a->json) {
        PrintJson(ProtoJson(*s));
      } else {
        PrintSessions({*s});
      }
      return kExitOk;
    });
    CLI::App* del =
        sessions->add_subcommand("delete", "delete a session with its captures and jobs");
    del->add_option("SESSION", a->id, "session id")->required();
    Bind(del, ctx, [a](Client& c) {
      absl::Status s = c.DeleteSession(a->id);
      if (!s.ok()) return Fail(s);
      std::cout << "deleted " << a->id << "\n";
      return kExitOk;
    });
  }

  // captures upload|add-point|list|get|delete
  {
    CLI::App* captures = app.add_subcommand("captures", "captures (one pose each) of a session");
    captures->require_subcommand(1);
    auto session_opt = [a](CLI::App* cmd) {
      cmd->add_option("-s,--session", a->session, "session id")->required();
    };
    CLI::App* up = captures->add_subcommand("upload", "upload one scan file of one pose");
    session_opt(up);
    up->add_option("--pose", a->pose, "pose id (>= 0)")->required();
    up->add_option("--joints", a->joints, "joint angles, degrees: q1,q2,...")->required();
    up->add_option("FILE", a->file, "scan file (.ply, .pcd, .xyz)")->required();
    up->add_flag("--json", a->json, "print the capture as JSON");
    Bind(up, ctx, [a](Client& c) {
      absl::StatusOr<std::vector<double>> q = ParseList(a->joints, "--joints");
      if (!q.ok()) return UsageError(std::string(q.status().message()));
      absl::StatusOr<v1::Capture> cap = c.UploadCaptureFile(a->session, a->pose, *q, a->file);
      if (!cap.ok()) return Fail(cap.status());
      if (a->json) {
        PrintJson(ProtoJson(*cap));
      } else {
        PrintCaptures({*cap});
      }
      if (cap->state() != v1::CAPTURE_STATE_ACCEPTED) {
        return Fail(absl::FailedPreconditionError(
            absl::StrCat("pose ", cap->pose_id(), " stored but rejected: ", cap->rejection_reason(),
                         " (upload a new scan at this pose to replace it)")));
      }
      return kExitOk;
    });
    CLI::App* add = captures->add_subcommand("add-point", "add a pose with a measured apex");
    session_opt(add);
    add->add_option("--pose", a->pose, "pose id (>= 0)")->required();
    add->add_option("--joints", a->joints, "joint angles, degrees: q1,q2,...")->required();
    add->add_option("--apex-mm", a->apex, "measured apex x,y,z (mm, scanner frame)")->required();
    add->add_flag("--json", a->json, "print the capture as JSON");
    Bind(add, ctx, [a](Client& c) {
      absl::StatusOr<std::vector<double>> q = ParseList(a->joints, "--joints");
      if (!q.ok()) return UsageError(std::string(q.status().message()));
      absl::StatusOr<std::vector<double>> p = ParseList(a->apex, "--apex-mm", 3);
      if (!p.ok()) return UsageError(std::string(p.status().message()));
      absl::StatusOr<v1::Capture> cap =
          c.AddMeasuredCapture(a->session, a->pose, *q, (*p)[0], (*p)[1], (*p)[2]);
      if (!cap.ok()) return Fail(cap.status());
      if (a->json) {
        PrintJson(ProtoJson(*cap));
      } else {
        PrintCaptures({*cap});
      }
      return kExitOk;
    });
    CLI::App* list = captures->add_subcommand("list", "the captures of a session, by pose");
    session_opt(list);
    list->add_flag("--json", a->json, "print JSON");
    Bind(list, ctx, [a](Client& c) {
      absl::StatusOr<std::vector<v1::Capture>> caps = c.ListCaptures(a->session);
      if (!caps.ok()) return Fail(caps.status());
      if (a->json) {
        nlohmann::json j = nlohmann::json::array();
        for (const auto& x : *caps) j.push_back(ProtoJson(x));
        PrintJson(j);
      } else {
        PrintCaptures(*caps);
      }
      return kExitOk;
    });
    CLI::App* get = captures->add_subcommand("get", "one capture with its feature result");
    session_opt(get);
    get->add_option("--pose", a->pose, "pose id")->required();
    get->add_flag("--json", a->json, "print JSON");
    Bind(get, ctx, [a](Client& c) {
      absl::StatusOr<v1::Capture> cap = c.GetCapture(a->session, a->pose);
      if (!cap.ok()) return Fail(cap.status());
      if (a->json) {
        PrintJson(ProtoJson(*cap));
        return kExitOk;
      }
      PrintCaptures({*cap});
      std::cout << "joints_deg";
      for (double q : cap->joints_deg()) std::cout << " " << Fixed(q, 4);
      std::cout << "\n";
      if (cap->has_feature()) {
        const v1::FeatureResult& f = cap->feature();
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
      return kExitOk;
    });
    CLI::App* del = captures->add_subcommand("delete", "delete one capture");
    session_opt(del);
    del->add_option("--pose", a->pose, "pose id")->required();
    Bind(del, ctx, [a](Client& c) {
      absl::Status s = c.DeleteCapture(a->session, a->pose);
      if (!s.ok()) return Fail(s);
      std::cout << "deleted pose " << a->pose << " of " << a->session << "\n";
      return kExitOk;
    });
  }

  // upload DIR
  {
    CLI::App* up = app.add_subcommand(
        "upload", "upload a whole dataset directory (poses.csv + scans, or points.csv)");
    up->add_option("DIR", a->file, "dataset directory")->required();
    up->add_option("-s,--session", a->session, "session id (default: create one)");
    up->add_option("--robot", a->robot, "robot model of a new session")->capture_default_str();
    up->add_option("--name", a->name, "display name of a new session");
    up->add_option("--leg-length-mm", a->leg_length_mm, "jig edge length of a new session");
    up->add_option("-j,--parallel", a->parallel, "concurrent uploads")
        ->check(CLI::Range(1, 16))
        ->capture_default_str();
    up->add_flag("--use-points", a->use_points,
                 "send points.csv's measured apexes even where a scan exists");
    up->add_flag("--json", a->json, "print the summary as JSON");
    Bind(up, ctx, [a, &ctx](Client& c) {
      absl::StatusOr<std::vector<calib::dataset::CaptureSource>> dataset =
          calib::dataset::ReadCaptureSources(a->file, a->use_points);
      if (!dataset.ok()) return Fail(dataset.status());
      std::string session_id = a->session;
      if (session_id.empty()) {
        absl::StatusOr<v1::Session> s =
            c.CreateSession(a->robot, a->name.empty() ? a->file : a->name,
                            a->leg_length_mm > 0 ? a->leg_length_mm : 0.0);
        if (!s.ok()) return Fail(s.status());
        session_id = s->session_id();
        if (!ctx.quiet) std::cerr << "created session " << session_id << "\n";
      }
      absl::StatusOr<UploadSummary> summary =
          UploadDataset(c, session_id, *dataset, a->parallel, !ctx.quiet);
      if (!summary.ok()) return Fail(summary.status());
      if (a->json) {
        nlohmann::json j;
        j["session_id"] = session_id;
        j["uploaded"] = summary->total;
        j["accepted"] = summary->accepted;
        j["seconds"] = summary->seconds;
        j["rejected"] = nlohmann::json::array();
        for (const auto& r : summary->rejected) {
          j["rejected"].push_back({{"pose_id", r.pose_id()}, {"reason", r.rejection_reason()}});
        }
        PrintJson(j);
      } else {
        PrintUploadSummary(session_id, *summary, std::cerr);
        std::cout << session_id << "\n";
      }
      return kExitOk;
    });
  }

  // calibrate
  {
    CLI::App* cal = app.add_subcommand("calibrate", "submit a calibration job; prints the job id");
    cal->add_option("-s,--session", a->session, "session id")->required();
    cal->add_flag("--wait", a->wait, "watch the job with progress until done, print the result");
    cal->add_flag("--json", a->json, "with --wait: print the finished job (whole result) as JSON");
    cal->add_option("--method", a->method, "lm (default) | paper")
        ->check(CLI::IsMember({"lm", "paper"}));
    cal->add_option("--pairs", a->pairs, "all (default) | reference")
        ->check(CLI::IsMember({"all", "reference"}));
    cal->add_option("--model", a->model, "distance (default) | position")
        ->check(CLI::IsMember({"distance", "position"}));
    cal->add_option("--loss", a->loss, "none (default) | huber | cauchy")
        ->check(CLI::IsMember({"none", "huber", "cauchy"}));
    cal->add_option("--loss-scale-mm", a->loss_scale_mm, "robust loss scale (0 = 0.1 mm)");
    cal->add_option("--pin", a->pin, "parameters kept at nominal, e.g. d1,tool_z")->delimiter(',');
    cal->add_option("--free", a->freed, "parameters identified anyway")->delimiter(',');
    cal->add_option("--k-folds", a->k_folds, "k-fold cross-validation too (0 = off)");
    cal->add_option("--test-fraction", a->test_fraction,
                    "held-out fraction of the poses (default 0.2; 0 = all train)")
        ->check(CLI::Range(0.0, 0.9));
    cal->add_option("--test-poses", a->test_poses, "explicit held-out pose ids")->delimiter(',');
    cal->add_option("--train-poses", a->train_poses, "explicit training pose ids")->delimiter(',');
    cal->add_option("--reference-pose", a->reference_pose, "reference pose id (default: smallest)");
    cal->add_option("--split-seed", a->split_seed, "seed of the random split")
        ->capture_default_str();
    cal->add_option("--max-iterations", a->max_iterations, "solver iterations (0 = 50)");
    cal->add_option("--deadline-s", a->deadline_s, "time limit of the job (0 = server default)");
    cal->add_option("--wait-timeout-s", a->wait_timeout_s, "give up waiting after this long")
        ->capture_default_str();
    cal->add_option("--truth", a->truth,
                    "with --wait: a model file of the true arm (simulation) to compare with");
    Bind(cal, ctx, [a, &ctx](Client& c) {
      v1::SubmitCalibrationRequest req;
      req.set_session_id(a->session);
      v1::CalibrationOptions* o = req.mutable_options();
      if (a->method == "paper") o->set_method(v1::METHOD_PAPER);
      if (a->method == "lm") o->set_method(v1::METHOD_LEVENBERG_MARQUARDT);
      if (a->pairs == "all") o->set_pairs(v1::PAIR_MODE_ALL_PAIRS);
      if (a->pairs == "reference") o->set_pairs(v1::PAIR_MODE_REFERENCE_POSE);
      if (a->model == "distance") o->set_model(v1::MEASUREMENT_MODEL_DISTANCE);
      if (a->model == "position") o->set_model(v1::MEASUREMENT_MODEL_POSITION);
      if (a->loss == "none") o->set_loss(v1::LOSS_NONE);
      if (a->loss == "huber") o->set_loss(v1::LOSS_HUBER);
      if (a->loss == "cauchy") o->set_loss(v1::LOSS_CAUCHY);
      o->set_loss_scale_mm(a->loss_scale_mm);
      o->set_max_iterations(a->max_iterations);
      o->set_k_folds(a->k_folds);
      for (const auto& p : a->pin) o->add_pinned_parameters(p);
      for (const auto& p : a->freed) o->add_freed_parameters(p);
      v1::Split* split = req.mutable_split();
      if (a->test_fraction >= 0) split->set_test_fraction(a->test_fraction);
      split->mutable_test_pose_ids()->Add(a->test_poses.begin(), a->test_poses.end());
      split->mutable_train_pose_ids()->Add(a->train_poses.begin(), a->train_poses.end());
      if (a->reference_pose >= 0) split->set_reference_pose_id(a->reference_pose);
      split->set_seed(a->split_seed);
      req.set_deadline_seconds(a->deadline_s);
      absl::StatusOr<v1::Job> job = c.SubmitCalibration(req);
      if (!job.ok()) return Fail(job.status());
      if (!a->wait) {
        if (a->json) {
          PrintJson(JobJson(*job));
        } else {
          std::cout << job->job_id() << "\n";
        }
        return kExitOk;
      }
      if (!ctx.quiet) std::cerr << "submitted job " << job->job_id() << "\n";
      calib::client::WaitOptions wait;
      wait.timeout = absl::Seconds(a->wait_timeout_s);
      absl::StatusOr<v1::Job> done = c.Wait(job->job_id(), ProgressPrinter(ctx.quiet), wait);
      if (!done.ok()) return Fail(done.status());
      if (a->json) {
        PrintJson(JobJson(*done));
      } else if (done->state() == v1::JOB_STATE_SUCCEEDED) {
        std::cout << "job " << done->job_id() << " succeeded\n\n";
        if (int rc = PrintResultTables(done->result(), std::cout, a->truth); rc != kExitOk) {
          return rc;
        }
      }
      return JobExit(*done);
    });
  }

  // jobs list|get|watch|cancel
  {
    CLI::App* jobs = app.add_subcommand("jobs", "calibration jobs");
    jobs->require_subcommand(1);
    CLI::App* list = jobs->add_subcommand("list", "jobs, newest first");
    list->add_option("-s,--session", a->session, "only this session's jobs");
    list->add_flag("--json", a->json, "print JSON");
    Bind(list, ctx, [a](Client& c) {
      absl::StatusOr<std::vector<v1::Job>> list_result = c.ListJobs(a->session);
      if (!list_result.ok()) return Fail(list_result.status());
      if (a->json) {
        nlohmann::json j = nlohmann::json::array();
        for (const auto& x : *list_result) j.push_back(JobJson(x));
        PrintJson(j);
      } else {
        PrintJobs(*list_result);
      }
      return kExitOk;
    });
    CLI::App* get = jobs->add_subcommand("get", "one job (exit 1 if it failed)");
    get->add_option("JOB", a->id, "job id")->required();
    get->add_flag("--json", a->json, "print JSON (with the whole result)");
    Bind(get, ctx, [a](Client& c) {
      absl::StatusOr<v1::Job> job = c.GetJob(a->id);
      if (!job.ok()) return Fail(job.status());
      if (a->json) {
        PrintJson(JobJson(*job));
      } else {
        PrintJobs({*job});
      }
      return job->done() ? JobExit(*job) : kExitOk;
    });
    CLI::App* watch = jobs->add_subcommand("watch", "follow a job's progress until it is done");
    watch->add_option("JOB", a->id, "job id")->required();
    watch->add_flag("--json", a->json, "print the finished job as JSON");
    watch->add_option("--wait-timeout-s", a->wait_timeout_s, "give up after this long")
        ->capture_default_str();
    Bind(watch, ctx, [a, &ctx](Client& c) {
      calib::client::WaitOptions wait;
      wait.timeout = absl::Seconds(a->wait_timeout_s);
      absl::StatusOr<v1::Job> done = c.Wait(a->id, ProgressPrinter(ctx.quiet), wait);
      if (!done.ok()) return Fail(done.status());
      if (a->json) {
        PrintJson(JobJson(*done));
      } else {
        PrintJobs({*done});
      }
      return JobExit(*done);
    });
    CLI::App* cancel = jobs->add_subcommand("cancel", "request cancellation of a job");
    cancel->add_option("JOB", a->id, "job id")->required();
    Bind(cancel, ctx, [a](Client& c) {
      absl::StatusOr<v1::Job> job = c.CancelJob(a->id);
      if (!job.ok()) return Fail(job.status());
      PrintJobs({*job});
      return kExitOk;
    });
  }

  // result JOB
  {
    CLI::App* res = app.add_subcommand("result", "the result of a succeeded job");
    res->add_option("JOB", a->id, "job id")->required();
    auto* json = res->add_flag("--json", a->json, "the whole result as JSON");
    res->add_flag("--yaml", a->yaml, "the whole result as YAML")->excludes(json);
    res->add_option("--model-out", a->model_out, "write the calibrated model file here");
    res->add_option("--truth", a->truth,
                    "a model file of the true arm (e.g. a simulated cell's truth/true_model.yaml)");
    Bind(res, ctx, [a](Client& c) {
      absl::StatusOr<v1::CalibrationResult> r = c.GetResult(a->id);
      if (!r.ok()) return Fail(r.status());
      if (!a->model_out.empty()) {
        std::ofstream out(a->model_out);
        out << r->calibrated_model_text();
        out.close();
        if (!out) {
          return Fail(absl::InternalError(absl::StrCat("cannot write ", a->model_out)));
        }
        std::cerr << "wrote calibrated model to " << a->model_out << "\n";
      }
      if (a->json) {
        PrintJson(ResultJson(*r));
      } else if (a->yaml) {
        std::cout << JsonToYaml(ResultJson(*r));
      } else {
        return PrintResultTables(*r, std::cout, a->truth);
      }
      return kExitOk;
    });
  }
}

}  // namespace calibctl
