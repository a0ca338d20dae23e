// calibd as a separate process (posix_spawn of the built binary, 127.0.0.1, a free port, a
// temporary data directory), driven through calib::client and through calibctl run as a
// subprocess. Truth comes from the simulated cell (calib::sim), not from the server.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <map>
#include <thread>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "absl/strings/strip.h"
#include "calib/client/client.h"
#include "calib/cloud/scan_io.h"
#include "calib/sim/cell.h"
#include "nlohmann/json.hpp"
#include "process_test.h"

namespace calib {
namespace {

using client::Client;

// How long one calibration job of these tests (at most 48 poses) may take, queueing
// included; they take seconds. Every wait below is bounded so that a job that never ends
// fails its test with the job's state instead of hanging it.
constexpr absl::Duration kJobTimeout = absl::Seconds(90);

absl::StatusOr<sim::VirtualCell> MakeCell(int poses, bool render, std::uint64_t seed) {
  sim::CellOptions options;
  options.num_poses = poses;
  options.seed = seed;
  options.apex_noise_mm = 0.02;
  options.render_scans = render;
  options.scan.density_pts_per_mm2 = 1.5;  // ~5k points a scan: quick, still accurate
  options.scan.noise_sigma_mm = 0.02;
  options.scan.seed = seed;
  return sim::SimulateCell(options);
}

absl::Span<const float> Xyz(const cloud::PointCloud& cloud) {
  return absl::Span<const float>(cloud.points.front().data(), 3 * cloud.points.size());
}

double Dist(const v1::Vec3& a, const Eigen::Vector3d& b) {
  return (Eigen::Vector3d(a.x(), a.y(), a.z()) - b).norm();
}

class IntegrationTest : public ::testing::Test {
 protected:
  void SetUp() override {
    data_dir_ = root_.path() + "/data";
    StartServer();
  }
  void TearDown() override {
    if (HasFailure() && server_.running()) {
      std::cerr << "---- calibd log ----\n" << server_.ReadLog() << "\n";
    }
  }

  void StartServer(const std::vector<std::string>& args = {"--workers", "2"}) {
    absl::Status s = server_.Start(kCalibd, data_dir_, args);
    ASSERT_TRUE(s.ok()) << s;
    client::ConnectionOptions options;
    options.call_timeout = absl::Seconds(60);
    absl::StatusOr<Client> c = Client::Connect(server_.address(), options);
    ASSERT_TRUE(c.ok()) << c.status();
    client_ = std::make_unique<Client>(*c);
  }

  RunResult Calibctl(std::vector<std::string> args, double timeout_s = 120) {
    args.insert(args.begin(), {"--server", server_.address(), "--quiet"});
    return RunProcess(kCalibctl, args, {}, timeout_s);
  }

  std::string NewSession() {
    absl::StatusOr<v1::Session> s = client_->CreateSession("rb5-850", "test");
    EXPECT_TRUE(s.ok()) << s.status();
    return s.ok() ? s->session_id() : "";
  }

  // Adds every pose of the cell as a measured capture (fast: no scans).
  void AddMeasured(const std::string& session, const sim::VirtualCell& cell) {
    for (std::size_t i = 0; i < cell.poses.size(); ++i) {
      const auto& p = cell.poses[i];
      absl::StatusOr<v1::Capture> c = client_->AddMeasuredCapture(
          session, static_cast<int>(i), p.joints_deg, p.measured_apex_mm.x(),
          p.measured_apex_mm.y(), p.measured_apex_mm.z());
      ASSERT_TRUE(c.ok()) << c.status();
    }
  }

  // Waits (on the job's watch stream, reconnecting) until the job is done, for at most
  // `timeout`. DEADLINE_EXCEEDED with the job's last state, attempt and progress when it is
  // not: a job that never finishes fails the test after `timeout`, it does not hang it.
  absl::StatusOr<v1::Job> WaitDone(const std::string& job_id, absl::Duration timeout) {
    client::WaitOptions wait;
    wait.timeout = timeout;
    wait.retry_interval = absl::Milliseconds(100);
    absl::StatusOr<v1::Job> done = client_->Wait(job_id, {}, wait);
    if (done.ok() || done.status().code() != absl::StatusCode::kDeadlineExceeded) return done;
    absl::StatusOr<v1::Job> now = client_->GetJob(job_id);
    return absl::DeadlineExceededError(absl::StrCat(
        done.status().message(), "; now: ",
        now.ok() ? absl::StrCat(v1::JobState_Name(now->state()), ", attempt ", now->attempt(),
                                ", stage '", now->progress().stage(), "'")
                 : now.status().ToString()));
  }

  TempDir root_;
  std::string data_dir_;
  CalibdProcess server_;
  std::unique_ptr<Client> client_;
};

TEST_F(IntegrationTest, WholeWorkflowThroughTheLibrary) {
  absl::StatusOr<sim::VirtualCell> cell = MakeCell(32, /*render=*/true, 11);
  ASSERT_TRUE(cell.ok()) << cell.status();

  absl::StatusOr<calib::client::HealthState> health = client_->CheckHealth();
  ASSERT_TRUE(health.ok()) << health.status();
  EXPECT_EQ(*health, client::HealthState::kServing);
  absl::StatusOr<std::vector<v1::RobotModel>> robots = client_->ListRobotModels();
  ASSERT_TRUE(robots.ok()) << robots.status();
  EXPECT_TRUE(std::any_of(robots->begin(), robots->end(),
                          [](const auto& m) { return m.name() == "rb5-850"; }));

  const std::string session = NewSession();
  for (std::size_t i = 0; i < cell->poses.size(); ++i) {
    const sim::CellPose& pose = cell->poses[i];
    absl::StatusOr<v1::Capture> c = client_->UploadCapture(session, static_cast<int>(i),
                                                           pose.joints_deg, Xyz(pose.scan->cloud));
    ASSERT_TRUE(c.ok()) << c.status();
    ASSERT_EQ(c->state(), v1::CAPTURE_STATE_ACCEPTED)
        << "pose " << i << ": " << c->rejection_reason();
    // The server's apex against the simulator's true apex: scan noise 0.02 mm over
    // thousands of points per face puts the floor at a few micrometres.
    EXPECT_LT(Dist(c->apex_mm(), pose.true_apex_mm), 0.01) << "pose " << i;
    EXPECT_EQ(c->point_count(), static_cast<std::int64_t>(pose.scan->cloud.size()));
    EXPECT_EQ(c->feature().face_normals_size(), 3);
  }
  absl::StatusOr<v1::Session> s = client_->GetSession(session);
  ASSERT_TRUE(s.ok()) << s.status();
  EXPECT_EQ(s->accepted_capture_count(), 32);

  absl::StatusOr<v1::Job> job = client_->SubmitCalibration(session);
  ASSERT_TRUE(job.ok()) << job.status();
  EXPECT_FALSE(job->job_id().empty());
  int updates = 0;
  client::WaitOptions wait;
  wait.timeout = kJobTimeout;
  absl::StatusOr<v1::Job> done = client_->Wait(
      job->job_id(),
      [&](const v1::JobProgress&) {
        ++updates;
        return true;
      },
      wait);
  ASSERT_TRUE(done.ok()) << done.status();
  ASSERT_EQ(done->state(), v1::JOB_STATE_SUCCEEDED) << done->error().message();
  EXPECT_GE(updates, 1);
  const v1::CalibrationResult& r = done->result();
  // The nominal model is wrong by the paper's Table 3 deltas (~mm): calibration must cut the
  // held-out error by far.
  ASSERT_GT(r.stats().test_after().count(), 0);
  EXPECT_LT(r.stats().test_after().rms_mm(), 0.5 * r.stats().test_before().rms_mm());
  EXPECT_LT(r.stats().test_after().rms_mm(), 0.1);
  EXPECT_GT(r.parameters_size(), 0);
  EXPECT_FALSE(r.calibrated_model_text().empty());

  absl::StatusOr<v1::CalibrationResult> fetched = client_->GetResult(job->job_id());
  ASSERT_TRUE(fetched.ok()) << fetched.status();
  EXPECT_EQ(fetched->parameters_size(), r.parameters_size());
  EXPECT_DOUBLE_EQ(fetched->stats().test_after().rms_mm(), r.stats().test_after().rms_mm());
}

TEST_F(IntegrationTest, WholeWorkflowThroughCalibctl) {
  const std::string dir = root_.path() + "/dataset";
  RunResult sim = Calibctl({"simulate", dir, "--poses", "30", "--density", "1.5", "--seed", "3"});
  ASSERT_EQ(sim.exit_code, 0) << sim.err;
  ASSERT_TRUE(std::filesystem::exists(dir + "/poses.csv"));

  RunResult up = Calibctl({"upload", dir, "--robot", "rb5-850", "-j", "2"});
  ASSERT_EQ(up.exit_code, 0) << up.err;
  const std::string session(absl::StripAsciiWhitespace(up.out));
  ASSERT_FALSE(session.empty());

  RunResult list = Calibctl({"captures", "list", "-s", session, "--json"});
  ASSERT_EQ(list.exit_code, 0) << list.err;
  const nlohmann::json caps = nlohmann::json::parse(list.out);
  ASSERT_EQ(caps.size(), 30u);
  for (const auto& c : caps) EXPECT_EQ(c["source"], "CAPTURE_SOURCE_SCAN");

  RunResult cal = Calibctl({"calibrate", "-s", session, "--wait", "--json"});
  ASSERT_EQ(cal.exit_code, 0) << cal.err;
  const nlohmann::json job = nlohmann::json::parse(cal.out);
  EXPECT_EQ(job["state"], "JOB_STATE_SUCCEEDED");
  EXPECT_EQ(job["done"], true);
  ASSERT_TRUE(job["result"]["parameters"].is_array());
  EXPECT_GT(job["result"]["parameters"].size(), 10u);
  const std::string job_id = job["job_id"];

  RunResult table = Calibctl({"result", job_id});
  ASSERT_EQ(table.exit_code, 0) << table.err;
  EXPECT_NE(table.out.find("before rms"), std::string::npos) << table.out;
  EXPECT_NE(table.out.find("identified"), std::string::npos) << table.out;

  // The parameter table next to the simulator's true arm; an unreadable truth file is an
  // error (exit 1), not a table without truth.
  RunResult truth = Calibctl({"result", job_id, "--truth", dir + "/truth/true_model.yaml"});
  ASSERT_EQ(truth.exit_code, 0) << truth.err;
  EXPECT_NE(truth.out.find("error/std"), std::string::npos) << truth.out;
  RunResult bad_truth = Calibctl({"result", job_id, "--truth", dir + "/no-such-model.yaml"});
  EXPECT_EQ(bad_truth.exit_code, 1);

  RunResult json = Calibctl({"result", job_id, "--json"});
  ASSERT_EQ(json.exit_code, 0) << json.err;
  const nlohmann::json result = nlohmann::json::parse(json.out);
  EXPECT_FALSE(result.contains("result_json")) << "the CalibrationResult message is the result";
  EXPECT_TRUE(result["stats"]["test_after"]["rms_mm"].is_number());
  EXPECT_TRUE(result["parameters"].is_array());
  EXPECT_FALSE(job["result"].contains("result_json"));

  const std::string model = root_.path() + "/calibrated.yaml";
  RunResult yaml = Calibctl({"result", job_id, "--yaml", "--model-out", model});
  ASSERT_EQ(yaml.exit_code, 0) << yaml.err;
  EXPECT_NE(yaml.out.find("parameters:"), std::string::npos);
  EXPECT_GT(std::filesystem::file_size(model), 100u);

  // The report: one HTML file, its path on stdout; "-" writes it to stdout; an unknown
  // job or an unwritable path is exit 1 with the reason.
  const std::string page = root_.path() + "/report.html";
  RunResult report = Calibctl({"report", job_id, "-o", page});
  ASSERT_EQ(report.exit_code, 0) << report.err;
  EXPECT_EQ(report.out, page + "\n");
  std::ifstream page_in(page);
  const std::string html((std::istreambuf_iterator<char>(page_in)), {});
  EXPECT_EQ(html.rfind("<!DOCTYPE html>", 0), 0u);
  EXPECT_NE(html.find("data-vega-target=\"chart-correlation\""), std::string::npos);
  EXPECT_NE(html.find(job_id), std::string::npos);
  RunResult to_stdout = Calibctl({"report", job_id, "-o", "-"});
  ASSERT_EQ(to_stdout.exit_code, 0) << to_stdout.err;
  EXPECT_EQ(to_stdout.out.size(), html.size());
  RunResult unknown = Calibctl({"report", "j-999999", "-o", page});
  EXPECT_EQ(unknown.exit_code, 1);
  EXPECT_NE(unknown.err.find("NOT_FOUND"), std::string::npos) << unknown.err;
  RunResult unwritable = Calibctl({"report", job_id, "-o", root_.path() + "/no/such/dir.html"});
  EXPECT_EQ(unwritable.exit_code, 1);
  EXPECT_NE(unwritable.err.find("cannot write the report"), std::string::npos) << unwritable.err;
  RunResult no_job = Calibctl({"report"});
  EXPECT_EQ(no_job.exit_code, 2);  // usage

  RunResult jobs = Calibctl({"jobs", "list", "-s", session});
  ASSERT_EQ(jobs.exit_code, 0) << jobs.err;
  EXPECT_NE(jobs.out.find(job_id), std::string::npos);
  EXPECT_NE(jobs.out.find("succeeded"), std::string::npos);

  RunResult health = Calibctl({"health"});
  EXPECT_EQ(health.exit_code, 0) << health.err;
  EXPECT_NE(health.out.find("SERVING"), std::string::npos);

  // Error path through the CLI: exit 1 and the status code name on stderr.
  RunResult missing = Calibctl({"sessions", "get", "s-does-not-exist"});
  EXPECT_EQ(missing.exit_code, 1);
  EXPECT_NE(missing.err.find("NOT_FOUND"), std::string::npos) << missing.err;
  RunResult few = Calibctl({"calibrate", "-s", NewSession()});
  EXPECT_EQ(few.exit_code, 1);
  EXPECT_NE(few.err.find("FAILED_PRECONDITION"), std::string::npos) << few.err;
}

// The full-pose model on real feature results: the orientations the server estimated
// from rendered scans (faces in the estimator's canonical order, so each pose's labelling
// of the symmetric jig is its own) reach the calibration, which identifies more than the
// distance model on the same captures and returns the jig's mounting rotation.
TEST_F(IntegrationTest, PoseModelUsesTheScansOrientations) {
  std::string session;
  ASSERT_NO_FATAL_FAILURE(SimulateAndUpload(server_, root_.path() + "/dataset", 30, 5, &session));
  RunResult distance = Calibctl({"calibrate", "-s", session, "--wait", "--json"});
  ASSERT_EQ(distance.exit_code, 0) << distance.err;
  RunResult pose = Calibctl({"calibrate", "-s", session, "--model", "pose", "--wait", "--json"});
  ASSERT_EQ(pose.exit_code, 0) << pose.err;
  const nlohmann::json d = nlohmann::json::parse(distance.out)["result"];
  const nlohmann::json p = nlohmann::json::parse(pose.out)["result"];
  EXPECT_EQ(p["model"], "MEASUREMENT_MODEL_POSE");
  EXPECT_GT(p["diagnostics"]["num_identified"].get<int>(),
            d["diagnostics"]["num_identified"].get<int>());
  ASSERT_EQ(p["diagnostics"]["flange_to_jig"]["rotation"].size(), 9u);
  ASSERT_EQ(p["diagnostics"]["scanner_from_base"]["rotation"].size(), 9u);
  // Held-out distance errors as good as the distance model's (same split, same seed).
  EXPECT_LE(p["stats"]["test_after"]["rms_mm"].get<double>(),
            1.5 * d["stats"]["test_after"]["rms_mm"].get<double>());
  RunResult text = Calibctl({"result", nlohmann::json::parse(pose.out)["job_id"]});
  ASSERT_EQ(text.exit_code, 0) << text.err;
  EXPECT_NE(text.out.find("pose model"), std::string::npos) << text.out;
}

TEST_F(IntegrationTest, UploadDirSummarisesRejectedScans) {
  const std::string dir = root_.path() + "/dataset";
  RunResult sim = Calibctl({"simulate", dir, "--poses", "12", "--density", "1.5"});
  ASSERT_EQ(sim.exit_code, 0) << sim.err;
  // Replace pose p005's scan by a flat plane: no jig in it.
  cloud::PointCloud plane;
  for (int i = 0; i < 80; ++i) {
    for (int k = 0; k < 80; ++k) plane.points.emplace_back(-40.f + i, -40.f + k, 650.f);
  }
  ASSERT_TRUE(cloud::WritePly(dir + "/scans/p005.ply", plane).ok());
  std::vector<std::string> args = {"--server", server_.address(), "upload",
                                   dir,        "--robot",         "rb5-850"};
  RunResult up = RunProcess(kCalibctl, args);
  ASSERT_EQ(up.exit_code, 0) << up.err;
  EXPECT_NE(up.err.find("11 accepted, 1 rejected"), std::string::npos) << up.err;
  EXPECT_NE(up.err.find("rejected scans:"), std::string::npos) << up.err;
  const std::string session(absl::StripAsciiWhitespace(up.out));
  absl::StatusOr<v1::Capture> c = client_->GetCapture(session, 5);
  ASSERT_TRUE(c.ok()) << c.status();
  EXPECT_EQ(c->state(), v1::CAPTURE_STATE_REJECTED);
  EXPECT_NE(up.err.find(c->rejection_reason()), std::string::npos) << up.err;

  // A directory that is not a dataset: exit 1 with NOT_FOUND, nothing created.
  RunResult bad = Calibctl({"upload", root_.path() + "/nothing-here"});
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_NE(bad.err.find("NOT_FOUND"), std::string::npos) << bad.err;
}

TEST_F(IntegrationTest, CellControllerExampleCalibratesADataset) {
  const std::string dir = root_.path() + "/dataset";
  RunResult sim = Calibctl({"simulate", dir, "--poses", "24", "--density", "1.5", "--seed", "8"});
  ASSERT_EQ(sim.exit_code, 0) << sim.err;
  const std::string model = root_.path() + "/model.yaml";
  RunResult r = RunProcess(kCellController, {"--server", server_.address(), dir, model});
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("24 of 24 scans accepted"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("held-out distance error"), std::string::npos) << r.out;
  EXPECT_GT(std::filesystem::file_size(model), 100u);
}

TEST_F(IntegrationTest, CalibctlDemoAgainstARunningServer) {
  RunResult r = Calibctl({"demo", "--poses", "20", "--density", "1.5", "--seed", "4"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("before rms"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("identified"), std::string::npos) << r.out;
}

TEST_F(IntegrationTest, ErrorPathsNeverStoreHalfACapture) {
  absl::StatusOr<sim::VirtualCell> cell = MakeCell(8, /*render=*/true, 5);
  ASSERT_TRUE(cell.ok()) << cell.status();
  const std::string session = NewSession();
  const sim::CellPose& pose = cell->poses[0];
  const auto xyz = Xyz(pose.scan->cloud);

  // Unknown session.
  EXPECT_EQ(client_->UploadCapture("s-nope", 0, pose.joints_deg, xyz).status().code(),
            absl::StatusCode::kNotFound);
  EXPECT_EQ(client_->GetSession("s-nope").status().code(), absl::StatusCode::kNotFound);
  // Wrong joint count.
  const std::vector<double> five(pose.joints_deg.begin(), pose.joints_deg.begin() + 5);
  absl::StatusOr<v1::Capture> bad = client_->UploadCapture(session, 0, five, xyz);
  EXPECT_EQ(bad.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(client_->AddMeasuredCapture(session, 0, five, 1, 2, 3).status().code(),
            absl::StatusCode::kInvalidArgument);
  // NaN point.
  std::vector<float> with_nan(xyz.begin(), xyz.end());
  with_nan[300] = std::numeric_limits<float>::quiet_NaN();
  EXPECT_EQ(client_->UploadCapture(session, 0, pose.joints_deg, with_nan).status().code(),
            absl::StatusCode::kInvalidArgument);
  // Empty scan.
  EXPECT_EQ(client_->UploadCapture(session, 0, pose.joints_deg, {}).status().code(),
            absl::StatusCode::kInvalidArgument);
  // Point count mismatch: a header announcing more points than are sent.
  {
    std::size_t sent = 0;
    absl::StatusOr<v1::UploadCaptureResponse> r =
        client_->connection().UploadCapture([&](v1::UploadCaptureRequest& m) {
          if (sent == 0) {
            auto* h = m.mutable_header();
            h->set_session_id(session);
            h->set_pose_id(0);
            h->mutable_joints_deg()->Add(pose.joints_deg.begin(), pose.joints_deg.end());
            h->set_point_format(v1::POINT_FORMAT_XYZ_F32_LE);
            h->set_point_count(static_cast<std::int64_t>(xyz.size() / 3 + 10));
          } else if (sent == 1) {
            m.set_chunk(reinterpret_cast<const char*>(xyz.data()), xyz.size() * sizeof(float));
          } else {
            return false;
          }
          ++sent;
          return true;
        });
    EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument) << r.status();
  }
  // A chunk above the server's 1 MiB limit.
  {
    client::ConnectionOptions big;
    big.chunk_bytes = 2 * 1024 * 1024;
    absl::StatusOr<std::shared_ptr<client::Connection>> conn =
        client::MakeConnection(server_.address(), big);
    ASSERT_TRUE(conn.ok());
    Client big_client(*conn, big);
    std::vector<float> many;
    while (many.size() * sizeof(float) < 3 * 1024 * 1024) {
      many.insert(many.end(), xyz.begin(), xyz.end());
    }
    absl::StatusOr<v1::Capture> r = big_client.UploadCapture(session, 0, pose.joints_deg, many);
    EXPECT_EQ(r.status().code(), absl::StatusCode::kResourceExhausted) << r.status();
  }
  // None of the above stored anything.
  absl::StatusOr<std::vector<v1::Capture>> caps = client_->ListCaptures(session);
  ASSERT_TRUE(caps.ok());
  EXPECT_TRUE(caps->empty()) << caps->size() << " captures stored by failed uploads";

  // A scan without a jig (a flat plane) is stored as REJECTED with a reason.
  std::vector<float> plane;
  for (int i = 0; i < 100; ++i) {
    for (int k = 0; k < 100; ++k) {
      plane.insert(plane.end(), {-50.f + i, -50.f + k, 700.f});
    }
  }
  absl::StatusOr<v1::Capture> rejected = client_->UploadCapture(session, 3, pose.joints_deg, plane);
  ASSERT_TRUE(rejected.ok()) << rejected.status();
  EXPECT_EQ(rejected->state(), v1::CAPTURE_STATE_REJECTED);
  EXPECT_FALSE(rejected->rejection_reason().empty());

  // Calibrate with too few captures: an error of the submit call.
  absl::StatusOr<v1::Job> few = client_->SubmitCalibration(session);
  EXPECT_EQ(few.status().code(), absl::StatusCode::kFailedPrecondition) << few.status();
  EXPECT_EQ(client_->GetJob("j-nope").status().code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(client_->CancelJob("j-nope").status().code(), absl::StatusCode::kNotFound);

  // Cancel: a job is cancelled (or had already finished); either way it ends done.
  AddMeasured(session, *MakeCell(30, false, 6));
  absl::StatusOr<v1::Job> job = client_->SubmitCalibration(session);
  ASSERT_TRUE(job.ok()) << job.status();
  absl::StatusOr<v1::Job> cancelled = client_->CancelJob(job->job_id());
  ASSERT_TRUE(cancelled.ok()) << cancelled.status();
  absl::StatusOr<v1::Job> final_job = WaitDone(job->job_id(), kJobTimeout);
  ASSERT_TRUE(final_job.ok()) << final_job.status();
  EXPECT_TRUE(final_job->state() == v1::JOB_STATE_CANCELLED ||
              final_job->state() == v1::JOB_STATE_SUCCEEDED)
      << v1::JobState_Name(final_job->state());
  if (final_job->state() == v1::JOB_STATE_CANCELLED) {
    EXPECT_EQ(final_job->error().code(), 1);  // CANCELLED
    EXPECT_EQ(client_->GetResult(job->job_id()).status().code(),
              absl::StatusCode::kFailedPrecondition);
  }
}

TEST_F(IntegrationTest, CapturesSurviveARestartBetweenUploadAndCalibration) {
  absl::StatusOr<sim::VirtualCell> cell = MakeCell(30, /*render=*/true, 21);
  ASSERT_TRUE(cell.ok()) << cell.status();
  const std::string session = NewSession();
  // Half as scans, half as measured apexes.
  std::map<int, v1::Capture> stored;
  for (std::size_t i = 0; i < cell->poses.size(); ++i) {
    const auto& p = cell->poses[i];
    absl::StatusOr<v1::Capture> c =
        i % 2 == 0
            ? client_->UploadCapture(session, static_cast<int>(i), p.joints_deg, Xyz(p.scan->cloud))
            : client_->AddMeasuredCapture(session, static_cast<int>(i), p.joints_deg,
                                          p.measured_apex_mm.x(), p.measured_apex_mm.y(),
                                          p.measured_apex_mm.z());
    ASSERT_TRUE(c.ok()) << c.status();
    stored[c->pose_id()] = *c;
  }
  absl::StatusOr<int> code = server_.Stop();
  ASSERT_TRUE(code.ok()) << code.status();
  EXPECT_EQ(*code, 0) << "calibd exit code after SIGTERM";
  StartServer();

  absl::StatusOr<std::vector<v1::Capture>> caps = client_->ListCaptures(session);
  ASSERT_TRUE(caps.ok()) << caps.status();
  ASSERT_EQ(caps->size(), stored.size());
  for (const auto& c : *caps) {
    const v1::Capture& before = stored.at(c.pose_id());
    EXPECT_EQ(c.state(), before.state());
    EXPECT_EQ(c.source(), before.source());
    EXPECT_EQ(c.apex_mm().x(), before.apex_mm().x());
    EXPECT_EQ(c.apex_mm().z(), before.apex_mm().z());
    ASSERT_EQ(c.joints_deg_size(), before.joints_deg_size());
    EXPECT_EQ(c.joints_deg(3), before.joints_deg(3));
    EXPECT_EQ(c.point_count(), before.point_count());
  }
  absl::StatusOr<v1::Job> job = client_->SubmitCalibration(session);
  ASSERT_TRUE(job.ok()) << job.status();
  absl::StatusOr<v1::Job> done = WaitDone(job->job_id(), kJobTimeout);
  ASSERT_TRUE(done.ok()) << done.status();
  EXPECT_EQ(done->state(), v1::JOB_STATE_SUCCEEDED) << done->error().message();
}

TEST_F(IntegrationTest, KillNineDuringAJobNeverLeavesItRunning) {
  absl::StatusOr<sim::VirtualCell> cell = MakeCell(48, false, 31);
  ASSERT_TRUE(cell.ok()) << cell.status();
  const std::string session = NewSession();
  AddMeasured(session, *cell);
  // Several jobs (all pairs, k-fold: more work each) so that some are queued or running
  // when the server dies.
  std::vector<std::string> ids;
  for (int k = 0; k < 4; ++k) {
    v1::SubmitCalibrationRequest req;
    req.set_session_id(session);
    req.mutable_options()->set_k_folds(5);
    absl::StatusOr<v1::Job> job = client_->SubmitCalibration(req);
    ASSERT_TRUE(job.ok()) << job.status();
    ids.push_back(job->job_id());
  }
  // The last job cannot have finished yet (two workers, four jobs just submitted): the
  // kill hits unfinished work. What each job was just before the kill:
  std::map<std::string, v1::Job> before;
  for (const std::string& id : ids) {
    absl::StatusOr<v1::Job> job = client_->GetJob(id);
    ASSERT_TRUE(job.ok()) << job.status();
    before[id] = *job;
  }
  EXPECT_FALSE(before[ids.back()].done())
      << "all jobs done before the kill: the test proves nothing";
  server_.Kill9();
  StartServer();
  // Whether a RUNNING job was interrupted (not only QUEUED ones) depends on timing; the log
  // says which happened.
  const bool interrupted_running =
      server_.ReadLog().find("interrupted by a restart") != std::string::npos;
  RecordProperty("interrupted_running_job", interrupted_running ? "yes" : "no");
  std::cerr << "kill -9 interrupted a running job: " << (interrupted_running ? "yes" : "no")
            << "\n";
  // Fail fast: the server recovers before it listens, so a job that was RUNNING at the kill
  // is now QUEUED, re-run (a higher attempt), done or FAILED; never RUNNING in the attempt
  // the kill ended.
  for (const std::string& id : ids) {
    if (before[id].state() != v1::JOB_STATE_RUNNING) continue;
    absl::StatusOr<v1::Job> job = client_->GetJob(id);
    ASSERT_TRUE(job.ok()) << id << ": " << job.status();
    ASSERT_FALSE(job->state() == v1::JOB_STATE_RUNNING && job->attempt() <= before[id].attempt())
        << id << " is still RUNNING in attempt " << job->attempt()
        << " after the restart: recovery did not re-queue or fail it";
  }
  for (const std::string& id : ids) {
    absl::StatusOr<v1::Job> job = WaitDone(id, kJobTimeout);
    ASSERT_TRUE(job.ok()) << id << ": " << job.status();
    EXPECT_TRUE(job->state() == v1::JOB_STATE_SUCCEEDED || job->state() == v1::JOB_STATE_FAILED)
        << id << " " << v1::JobState_Name(job->state());
    if (job->state() == v1::JOB_STATE_SUCCEEDED) {
      EXPECT_TRUE(client_->GetResult(id).ok());
    }
  }
}

TEST_F(IntegrationTest, TwoClientsUploadingAtOnce) {
  absl::StatusOr<sim::VirtualCell> cell = MakeCell(16, /*render=*/true, 41);
  ASSERT_TRUE(cell.ok()) << cell.status();
  const std::string sessions[2] = {NewSession(), NewSession()};
  absl::Status errors[2];
  auto upload = [&](int who) {
    absl::StatusOr<Client> c = Client::Connect(server_.address());
    if (!c.ok()) {
      errors[who] = c.status();
      return;
    }
    for (std::size_t i = who; i < cell->poses.size(); i += 2) {
      const auto& p = cell->poses[i];
      absl::StatusOr<v1::Capture> r =
          c->UploadCapture(sessions[who], static_cast<int>(i), p.joints_deg, Xyz(p.scan->cloud));
      if (!r.ok()) {
        errors[who] = r.status();
        return;
      }
      if (r->state() != v1::CAPTURE_STATE_ACCEPTED || Dist(r->apex_mm(), p.true_apex_mm) > 0.01) {
        errors[who] =
            absl::InternalError(absl::StrCat("pose ", i, " wrong: ", r->rejection_reason()));
        return;
      }
    }
  };
  std::thread a(upload, 0), b(upload, 1);
  a.join();
  b.join();
  ASSERT_TRUE(errors[0].ok()) << errors[0];
  ASSERT_TRUE(errors[1].ok()) << errors[1];
  for (int who = 0; who < 2; ++who) {
    absl::StatusOr<std::vector<v1::Capture>> caps = client_->ListCaptures(sessions[who]);
    ASSERT_TRUE(caps.ok());
    ASSERT_EQ(caps->size(), 8u);
    for (const auto& c : *caps) {
      EXPECT_EQ(c.pose_id() % 2, who) << "a capture landed in the wrong session";
      EXPECT_LT(Dist(c.apex_mm(), cell->poses[c.pose_id()].true_apex_mm), 0.01);
    }
  }
}

}  // namespace
}  // namespace calib
