// URDF models end to end through a real calibd (separate process) and calibctl: register
// a URDF chain (converted on the server), calibrate a virtual cell of that arm, export the
// calibrated model as URDF and as a D-H table. The exported URDF is reloaded with urdfdom
// and its own transform chain must reproduce the calibrated model's FK.
#include <gtest/gtest.h>
#include <urdf_parser/urdf_parser.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "absl/strings/str_split.h"
#include "absl/strings/strip.h"
#include "calib/client/client.h"
#include "calib/kinematics/forward_kinematics.h"
#include "calib/kinematics/model_file.h"
#include "calib/sim/cell.h"
#include "calib/urdf/urdf_import.h"
#include "calibd_client_test.h"
#include "nlohmann/json.hpp"
#include "process_test.h"
#include "support/urdf_chain.h"

namespace calib {
namespace {

using Eigen::Isometry3d;
using Eigen::Vector3d;

const std::string kData = URDF_DATA_DIR;

std::string ReadFile(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

class UrdfIntegrationTest : public CalibdClientTest {};

TEST_F(UrdfIntegrationTest, RegisterUrdfCalibrateAndExport) {
  // Register: the server converts the chain.
  RunResult reg = Calibctl({"robots", "register", kData + "/rb5_850.urdf", "--base", "world",
                            "--tip", "jig_apex", "--name", "rb5-urdf"});
  ASSERT_EQ(reg.exit_code, 0) << reg.err;
  EXPECT_EQ(reg.out, "rb5-urdf\n");
  RunResult get = Calibctl({"robots", "get", "rb5-urdf", "--json"});
  ASSERT_EQ(get.exit_code, 0) << get.err;
  const nlohmann::json robot = nlohmann::json::parse(get.out);
  EXPECT_EQ(robot["joint_count"], 6);
  EXPECT_EQ(robot["links"][0]["joint_type"], "JOINT_TYPE_REVOLUTE");
  absl::StatusOr<kinematics::RobotModel> nominal =
      kinematics::ParseModelYaml(robot["model_text"].get<std::string>());
  ASSERT_TRUE(nominal.ok()) << nominal.status();
  // What the server stored is the library's conversion.
  absl::StatusOr<kinematics::RobotModel> local =
      urdf::LoadUrdfModel(kData + "/rb5_850.urdf", "world", "jig_apex");
  ASSERT_TRUE(local.ok()) << local.status();
  EXPECT_EQ(kinematics::GetParameters(*nominal), kinematics::GetParameters(*local));

  // A prismatic chain registers too, its joint types and mm limits in the answer.
  RunResult track = Calibctl({"robots", "register", kData + "/track_arm.urdf", "--base", "floor",
                              "--tip", "tip", "--json"});
  ASSERT_EQ(track.exit_code, 0) << track.err;
  const nlohmann::json track_model = nlohmann::json::parse(track.out);
  EXPECT_EQ(track_model["name"], "track-arm");
  EXPECT_EQ(track_model["links"][0]["joint_type"], "JOINT_TYPE_PRISMATIC");
  EXPECT_DOUBLE_EQ(track_model["links"][0]["joint_max_mm"].get<double>(), 3500.0);
  EXPECT_TRUE(track_model.contains("base_xyz_mm"));

  // A virtual cell of that arm: the true arm is the URDF's nominal with errors.
  kinematics::RobotModel truth = *nominal;
  std::mt19937_64 rng(5);
  std::normal_distribution<double> g(0.0, 1.0);
  for (int i = 0; i < kinematics::NumParameters(truth); ++i) {
    const double sigma = kinematics::ParameterIsAngle(i, truth.num_joints()) ? 0.05 : 0.3;
    kinematics::SetParameter(truth, i, kinematics::GetParameter(truth, i) + sigma * g(rng));
  }
  sim::CellOptions options;
  options.num_poses = 40;
  options.seed = 9;
  options.apex_noise_mm = 0.01;
  options.render_scans = false;
  options.nominal = *nominal;
  options.true_model = truth;
  absl::StatusOr<sim::VirtualCell> cell = sim::SimulateCell(options);
  ASSERT_TRUE(cell.ok()) << cell.status();
  absl::StatusOr<v1::Session> session = client_->CreateSession("rb5-urdf", "urdf test");
  ASSERT_TRUE(session.ok()) << session.status();
  for (size_t i = 0; i < cell->poses.size(); ++i) {
    const auto& p = cell->poses[i];
    absl::StatusOr<v1::Capture> c = client_->AddMeasuredCapture(
        session->session_id(), static_cast<int>(i), p.joints_deg, p.measured_apex_mm.x(),
        p.measured_apex_mm.y(), p.measured_apex_mm.z());
    ASSERT_TRUE(c.ok()) << c.status();
  }
  RunResult cal = Calibctl({"calibrate", "-s", session->session_id(), "--wait", "--json"});
  ASSERT_EQ(cal.exit_code, 0) << cal.err;
  const nlohmann::json job = nlohmann::json::parse(cal.out);
  ASSERT_EQ(job["state"], "JOB_STATE_SUCCEEDED") << cal.out;
  const std::string job_id = job["job_id"];

  // Export: URDF, D-H table (YAML and CSV), and the model file to compare with.
  const std::string dir = root_.path();
  RunResult res = Calibctl({"result", job_id, "--model-out", dir + "/cal.yaml", "--urdf-out",
                            dir + "/cal.urdf", "--dh-out", dir + "/cal_dh.csv"});
  ASSERT_EQ(res.exit_code, 0) << res.err;
  RunResult res_yaml = Calibctl({"result", job_id, "--dh-out", dir + "/cal_dh.yaml"});
  ASSERT_EQ(res_yaml.exit_code, 0) << res_yaml.err;
  absl::StatusOr<kinematics::RobotModel> calibrated = kinematics::LoadModelFile(dir + "/cal.yaml");
  ASSERT_TRUE(calibrated.ok()) << calibrated.status();
  EXPECT_NE(kinematics::GetParameters(*calibrated), kinematics::GetParameters(*nominal));

  const ::urdf::ModelInterfaceSharedPtr reloaded = ::urdf::parseURDF(ReadFile(dir + "/cal.urdf"));
  ASSERT_NE(reloaded, nullptr);
  std::uniform_real_distribution<double> u(-170, 170);
  for (int trial = 0; trial < 50; ++trial) {
    std::vector<double> q(6);
    for (double& v : q) v = u(rng);
    const Isometry3d want = *kinematics::ToolPose(*calibrated, q);
    const Isometry3d got =
        testing::UrdfChainPose(testing::UrdfJoints(*reloaded, "base_link", "tool"), q);
    EXPECT_LT((got.translation() - want.translation()).norm(), 1e-8) << trial;
    EXPECT_LT((got.linear() - want.linear()).norm(), 1e-12) << trial;
  }

  const std::vector<std::string> csv =
      absl::StrSplit(ReadFile(dir + "/cal_dh.csv"), '\n', absl::SkipEmpty());
  ASSERT_EQ(csv.size(), 7u);
  EXPECT_EQ(csv[0].rfind("joint,joint_type,a_mm,alpha_deg,d_mm,theta_offset_deg,beta_deg", 0), 0u);
  const std::vector<std::string> row2 = absl::StrSplit(csv[2], ',');
  EXPECT_EQ(std::stod(row2[2]), calibrated->links[1].a_mm);
  EXPECT_NE(ReadFile(dir + "/cal_dh.yaml").find("joint_type: revolute"), std::string::npos);

  RunResult bad_ext = Calibctl({"result", job_id, "--dh-out", dir + "/cal_dh.txt"});
  EXPECT_EQ(bad_ext.exit_code, 2) << bad_ext.err;
  RunResult unwritable = Calibctl({"result", job_id, "--urdf-out", dir + "/no/such/dir.urdf"});
  EXPECT_EQ(unwritable.exit_code, 1);
  EXPECT_NE(unwritable.err.find("cannot write"), std::string::npos) << unwritable.err;
}

TEST_F(UrdfIntegrationTest, RegisterErrorsAreClearStatuses) {
  struct Case {
    std::vector<std::string> args;
    int exit_code;
    std::string message;
  };
  const std::string ur5e = kData + "/ur5e.urdf";
  const std::vector<Case> cases = {
      {{"robots", "register", ur5e, "--base", "base_link", "--tip", "tool9"},
       1,
       "INVALID_ARGUMENT: the URDF has no link 'tool9' (the tip link"},
      {{"robots", "register", ur5e, "--base", "tool0", "--tip", "base_link"},
       1,
       "INVALID_ARGUMENT: link 'tool0' is not an ancestor of link 'base_link'"},
      {{"robots", "register", kData + "/broken.urdf", "--base", "base", "--tip", "arm"},
       1,
       "INVALID_ARGUMENT: the URDF does not parse"},
      {{"robots", "register", ur5e, "--base", "base_link"}, 2, "--tip"},
      {{"robots", "register", ur5e, "--base", "base_link", "--tip", "tool0", "--name", "ur5e"},
       1,
       "ALREADY_EXISTS"},
  };
  for (const Case& c : cases) {
    RunResult r = Calibctl(c.args);
    EXPECT_EQ(r.exit_code, c.exit_code) << c.message << "\n" << r.err;
    EXPECT_NE(r.err.find(c.message), std::string::npos) << r.err;
  }
  // The client library's call, under another name: the UR5e chain with its 6 joints.
  absl::StatusOr<v1::RobotModel> ur =
      client_->CreateRobotModelFromUrdf(ReadFile(ur5e), "base_link", "tool0", "ur5e-urdf");
  ASSERT_TRUE(ur.ok()) << ur.status();
  EXPECT_EQ(ur->joint_count(), 6);
  EXPECT_EQ(ur->name(), "ur5e-urdf");
}

}  // namespace
}  // namespace calib
