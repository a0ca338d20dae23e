// calibctl compensate through a real calibd (separate processes): a calibration job on the
// virtual cell, then held-out targets compensated with --job and with --model. Truth is the
// cell's true arm (the paper's Table 3 RB5-850), not the server's output: the true arm's
// tool at the corrected joints must be much closer to the nominal targets than at the
// nominal joints, compared after the best rigid fit of the frame (computed here).
#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_split.h"
#include "calib/client/client.h"
#include "calib/kinematics/forward_kinematics.h"
#include "calib/kinematics/presets.h"
#include "calib/sim/cell.h"
#include "calibd_client_test.h"
#include "nlohmann/json.hpp"
#include "process_test.h"
#include "support/rigid_fit.h"

namespace calib {
namespace {

using client::Client;

sim::VirtualCell Cell(int poses, std::uint64_t seed) {
  sim::CellOptions o;
  o.num_poses = poses;
  o.seed = seed;
  o.apex_noise_mm = 0.02;
  absl::StatusOr<sim::VirtualCell> cell = sim::SimulateCell(o);
  EXPECT_TRUE(cell.ok()) << cell.status();
  return *cell;
}

std::string ReadFile(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::vector<std::vector<std::string>> ReadCsv(const std::string& path) {
  std::vector<std::vector<std::string>> rows;
  for (absl::string_view line : absl::StrSplit(ReadFile(path), '\n', absl::SkipEmpty())) {
    rows.push_back(absl::StrSplit(line, ','));
  }
  return rows;
}

class CompensationIntegrationTest : public CalibdClientTest {
 protected:
  // A succeeded calibration job of 48 measured poses of the cell (seed 11).
  std::string CalibratedJob() {
    absl::StatusOr<v1::Session> s = client_->CreateSession("rb5-850", "compensation");
    EXPECT_TRUE(s.ok()) << s.status();
    const sim::VirtualCell cell = Cell(48, 11);
    for (size_t i = 0; i < cell.poses.size(); ++i) {
      const sim::CellPose& p = cell.poses[i];
      EXPECT_TRUE(client_
                      ->AddMeasuredCapture(s->session_id(), static_cast<int>(i), p.joints_deg,
                                           p.measured_apex_mm.x(), p.measured_apex_mm.y(),
                                           p.measured_apex_mm.z())
                      .ok());
    }
    absl::StatusOr<v1::Job> job = client_->SubmitCalibration(s->session_id());
    EXPECT_TRUE(job.ok()) << job.status();
    client::WaitOptions wait;
    wait.timeout = absl::Seconds(90);
    absl::StatusOr<v1::Job> done = client_->Wait(job->job_id(), {}, wait);
    EXPECT_TRUE(done.ok()) << done.status();
    EXPECT_EQ(done->state(), v1::JOB_STATE_SUCCEEDED) << done->error().message();
    return job->job_id();
  }
};

TEST_F(CompensationIntegrationTest, HeldOutTargetsThroughCalibctl) {
  const std::string job = CalibratedJob();
  // Held-out nominal joint targets (another cell seed), then one position 3 m away.
  const sim::VirtualCell held_out = Cell(16, 12);
  const std::string targets = root_.path() + "/targets.csv";
  {
    std::ofstream t(targets);
    t << "# held-out joints\nq1,q2,q3,q4,q5,q6\n";
    for (const sim::CellPose& p : held_out.poses) {
      t << absl::StrJoin(p.joints_deg, ",", [](std::string* out, double q) {
        absl::StrAppend(out, absl::StrFormat("%.9f", q));
      }) << "\n";
    }
  }
  const std::string out = root_.path() + "/out.csv";
  RunResult r = Calibctl({"compensate", "--job", job, "--targets", targets, "-o", out});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto rows = ReadCsv(out);
  ASSERT_EQ(rows.size(), held_out.poses.size() + 1);
  EXPECT_EQ(absl::StrJoin(rows[0], ","),
            "target,q1_deg,q2_deg,q3_deg,q4_deg,q5_deg,q6_deg,residual_mm,reachable,x_mm,y_mm,"
            "z_mm,rx_deg,ry_deg,rz_deg");

  const kinematics::RobotModel nominal = kinematics::Rb5_850();
  const kinematics::RobotModel truth = kinematics::Rb5_850Table3();
  std::vector<Eigen::Vector3d> goal, at_nominal, at_corrected;
  for (size_t k = 0; k < held_out.poses.size(); ++k) {
    const std::vector<std::string>& row = rows[k + 1];
    ASSERT_EQ(row.size(), 15u);
    EXPECT_EQ(row[0], std::to_string(k + 1));
    EXPECT_EQ(row[8], "true") << "target " << k + 1;
    std::vector<double> q(6);
    for (size_t j = 0; j < 6; ++j) ASSERT_TRUE(absl::SimpleAtod(row[j + 1], &q[j]));
    const std::vector<double>& qn = held_out.poses[k].joints_deg;
    goal.push_back(*kinematics::ToolPosition(nominal, qn));
    at_nominal.push_back(*kinematics::ToolPosition(truth, qn));
    at_corrected.push_back(*kinematics::ToolPosition(truth, q));
    // The filtered target is the nominal model's position of the corrected joints.
    double x = 0;
    ASSERT_TRUE(absl::SimpleAtod(row[9], &x));
    EXPECT_NEAR(x, kinematics::ToolPosition(nominal, q)->x(), 1e-5);
  }
  const double before = testing::ErrorsAfterRigidFit(at_nominal, goal).mean_mm;
  const double after = testing::ErrorsAfterRigidFit(at_corrected, goal).mean_mm;
  EXPECT_GT(before, 0.5);
  EXPECT_LT(after, 0.2 * before) << "before " << before << " mm, after " << after << " mm";

  // The same through --model (the job's calibrated model file): the same joints.
  const std::string model = root_.path() + "/calibrated.yaml";
  ASSERT_EQ(Calibctl({"result", job, "--model-out", model}).exit_code, 0);
  const std::string out2 = root_.path() + "/out2.csv";
  r = Calibctl({"compensate", "--model", model, "--targets", targets, "-o", out2});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(ReadFile(out2), ReadFile(out));
}

TEST_F(CompensationIntegrationTest, UnreachableTargetsAndWrongRequests) {
  const std::string model = root_.path() + "/table3.yaml";
  // An inline "calibrated" model: the Table 3 arm (the cell's true arm).
  absl::StatusOr<v1::RobotModel> t3 = client_->GetRobotModel("rb5-850-table3");
  ASSERT_TRUE(t3.ok()) << t3.status();
  std::ofstream(model) << t3->model_text();

  const std::string targets = root_.path() + "/far.csv";
  std::ofstream(targets) << "target,x_mm,y_mm,z_mm,q1,q2,q3,q4,q5,q6\n"
                         << "near,500,-100,500,0,0,80,105,-90,0\n"
                         << "far,3000,0,0,0,0,80,105,-90,0\n";
  RunResult r = Calibctl(
      {"compensate", "--model", model, "--nominal", "rb5-850", "--targets", targets, "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j["results"].size(), 2u);
  EXPECT_TRUE(j["results"][0]["reachable"].get<bool>()) << j["results"][0]["reason"];
  EXPECT_FALSE(j["results"][1]["reachable"].get<bool>());
  EXPECT_NE(j["results"][1]["reason"].get<std::string>().find("does not reach"), std::string::npos)
      << j["results"][1]["reason"];
  EXPECT_EQ(j["nominal_model_name"], "rb5-850");

  // Wrong requests: clear statuses, exit 1.
  const std::string bad = root_.path() + "/bad.csv";
  std::ofstream(bad) << "q1,q2,q3\n1,2,3\n";
  r = Calibctl({"compensate", "--model", model, "--nominal", "rb5-850", "--targets", bad});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("calibctl: INVALID_ARGUMENT: target 1: 3 nominal joint values given, "
                       "the model has 6 joints"),
            std::string::npos)
      << r.err;
  r = Calibctl({"compensate", "--job", "j-nope", "--targets", targets});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("calibctl: NOT_FOUND"), std::string::npos) << r.err;
  // The name inside the Table 3 file is a preset, so without --nominal it is its own nominal:
  // a model file naming an unknown robot needs --nominal.
  const std::string unnamed = root_.path() + "/unnamed.yaml";
  std::string text = t3->model_text();
  text.replace(text.find("rb5-850-table3"), 14, "my-arm");
  std::ofstream(unnamed) << text;
  r = Calibctl({"compensate", "--model", unnamed, "--targets", targets});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("calibctl: NOT_FOUND: nominal model"), std::string::npos) << r.err;
  std::ofstream(root_.path() + "/broken.yaml") << "links: [oops\n";
  r = Calibctl({"compensate", "--model", root_.path() + "/broken.yaml", "--nominal", "rb5-850",
                "--targets", targets});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("calibctl: INVALID_ARGUMENT: model_text:"), std::string::npos) << r.err;
  const std::string typo = root_.path() + "/typo.csv";
  std::ofstream(typo) << "q1,q2,q3,q4,q5,q7\n0,0,0,0,0,0\n";
  r = Calibctl({"compensate", "--model", model, "--targets", typo});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("q6 is missing"), std::string::npos) << r.err;
  r = Calibctl({"compensate", "--targets", targets});
  EXPECT_EQ(r.exit_code, 2) << r.err;
}

}  // namespace
}  // namespace calib
