// calibctl as a subprocess, commands that need no server: estimate, usage errors, exit
// codes. The apex truth comes from the simulator, not from the estimator.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>

#include "calib/cloud/scan_io.h"
#include "calib/sim/scanner.h"
#include "nlohmann/json.hpp"
#include "process_test.h"

namespace calib {
namespace {

struct Scene {
  feature::JigPose pose;
  std::string path;
};

Scene WriteJigScan(const std::string& dir, std::uint64_t seed) {
  Scene scene;
  scene.pose = sim::FacingPose(Eigen::Vector3d(12.5, -30.0, 690.0), 15.0, 20.0, seed);
  sim::ScanOptions options;
  options.target_points = 30000;
  options.noise_sigma_mm = 0.02;
  options.seed = seed;
  absl::StatusOr<sim::RenderedScan> scan = sim::RenderScan({}, {scene.pose}, options);
  EXPECT_TRUE(scan.ok()) << scan.status();
  scene.path = dir + "/jig_" + std::to_string(seed) + ".ply";
  EXPECT_TRUE(cloud::WritePly(scene.path, scan->cloud).ok());
  return scene;
}

Eigen::Vector3d Vec3(const nlohmann::json& v) {
  return Eigen::Vector3d(v["x"].get<double>(), v["y"].get<double>(), v["z"].get<double>());
}

TEST(CalibctlEstimate, JsonApexMatchesSimulatorTruth) {
  TempDir dir;
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    const Scene scene = WriteJigScan(dir.path(), seed);
    const RunResult r = RunProcess(kCalibctl, {"estimate", scene.path, "--json"});
    ASSERT_EQ(r.exit_code, 0) << r.err;
    // The calib.v1.FeatureResult message in protobuf's JSON mapping (the schema of a
    // capture's `feature`): Vec3 as {x, y, z}, int64 as strings.
    const nlohmann::json j = nlohmann::json::parse(r.out);
    ASSERT_TRUE(j.contains("apex_mm")) << r.out;
    const Eigen::Vector3d apex = Vec3(j["apex_mm"]);
    // 30k points at 0.02 mm noise: the least-squares floor is ~0.5 um; 10 um is generous
    // and still far below a wrong-corner or wrong-face error (millimetres).
    EXPECT_LT((apex - scene.pose.apex_mm).norm(), 0.01) << "seed " << seed;
    ASSERT_EQ(j["face_normals"].size(), 3u);
    for (int f = 0; f < 3; ++f) {
      const Eigen::Vector3d n = Vec3(j["face_normals"][f]);
      EXPECT_NEAR(n.norm(), 1.0, 1e-9);
      // Each estimated normal is one of the true outward normals (faces are symmetric).
      double best = 0;
      for (int t = 0; t < 3; ++t) best = std::max(best, n.dot(scene.pose.FaceNormal(t)));
      EXPECT_GT(best, std::cos(0.1 * M_PI / 180.0)) << "face " << f;
      EXPECT_GT(j["faces"][f]["point_count"].get<int>(), 1000);
    }
    EXPECT_LT(j["orthogonality_error_deg"].get<double>(), 0.2);
    EXPECT_GT(std::stoll(j["points_in"].get<std::string>()), 10000);
    // The three axes: a proper rotation whose columns are minus the face normals.
    const Eigen::Vector3d x = Vec3(j["axis_x"]), y = Vec3(j["axis_y"]), z = Vec3(j["axis_z"]);
    EXPECT_NEAR(x.cross(y).dot(z), 1.0, 1e-9);
    EXPECT_NEAR((x + Vec3(j["face_normals"][0])).norm(), 0.0, 0.01);
    // The overall RMS pools the faces' RMS by their point counts.
    double sum_sq = 0, n = 0;
    for (int f = 0; f < 3; ++f) {
      const double count = j["faces"][f]["point_count"].get<double>();
      sum_sq += count * std::pow(j["faces"][f]["rms_residual_mm"].get<double>(), 2);
      n += count;
    }
    EXPECT_NEAR(j["rms_residual_mm"].get<double>(), std::sqrt(sum_sq / n), 1e-12);
    EXPECT_GT(j["estimate_ms"].get<double>(), 0.0);
  }
}

TEST(CalibctlEstimate, TableShowsApexAndFaces) {
  TempDir dir;
  const Scene scene = WriteJigScan(dir.path(), 5);
  const RunResult r = RunProcess(kCalibctl, {"estimate", scene.path});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("apex_mm"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("normal_x"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("orthogonality error"), std::string::npos) << r.out;
}

TEST(CalibctlEstimate, ScanWithoutJigFailsWithReasonOnStderr) {
  TempDir dir;
  // A flat, noisy plane: no corner anywhere.
  cloud::PointCloud plane;
  std::mt19937 rng(3);
  std::normal_distribution<float> noise(0.f, 0.02f);
  for (int i = 0; i < 150; ++i) {
    for (int k = 0; k < 150; ++k) {
      plane.points.emplace_back(-40.f + 0.5f * i, -40.f + 0.5f * k, 700.f + noise(rng));
    }
  }
  const std::string path = dir.path() + "/plane.ply";
  ASSERT_TRUE(cloud::WritePly(path, plane).ok());
  const RunResult r = RunProcess(kCalibctl, {"estimate", path, "--json"});
  EXPECT_EQ(r.exit_code, 1) << r.out;
  EXPECT_TRUE(r.out.empty()) << "no JSON on failure: " << r.out;
  EXPECT_EQ(r.err.rfind("calibctl: ", 0), 0u) << r.err;
  EXPECT_TRUE(r.err.find("NOT_FOUND") != std::string::npos ||
              r.err.find("FAILED_PRECONDITION") != std::string::npos)
      << r.err;
}

TEST(CalibctlEstimate, MissingFileIsNotFound) {
  const RunResult r = RunProcess(kCalibctl, {"estimate", "/nonexistent/x.ply"});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("NOT_FOUND"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("/nonexistent/x.ply"), std::string::npos) << r.err;
}

TEST(CalibctlUsage, BadCommandLinesExitWithCode2) {
  EXPECT_EQ(RunProcess(kCalibctl, {}).exit_code, 2);
  EXPECT_EQ(RunProcess(kCalibctl, {"frobnicate"}).exit_code, 2);
  EXPECT_EQ(RunProcess(kCalibctl, {"estimate"}).exit_code, 2);  // FILE missing
  EXPECT_EQ(RunProcess(kCalibctl, {"sessions"}).exit_code, 2);  // sub-subcommand missing
  EXPECT_EQ(RunProcess(kCalibctl, {"estimate", "x.ply", "--strategy", "magic"}).exit_code, 2);
  const RunResult help = RunProcess(kCalibctl, {"--help"});
  EXPECT_EQ(help.exit_code, 0);
  for (const char* cmd : {"estimate", "robots", "sessions", "captures", "upload", "calibrate",
                          "jobs", "result", "health"}) {
    EXPECT_NE(help.out.find(cmd), std::string::npos) << cmd;
  }
}

TEST(CalibctlServer, UnreachableServerIsUnavailableWithTheAddress) {
  // Port 1 on loopback: nothing listens there.
  for (const auto& args : std::vector<std::vector<std::string>>{
           {"--server", "127.0.0.1:1", "--timeout", "1", "health"},
           {"health", "--server", "127.0.0.1:1", "--timeout", "1"}}) {
    const RunResult r = RunProcess(kCalibctl, args);
    EXPECT_EQ(r.exit_code, 1);
    EXPECT_NE(r.err.find("UNAVAILABLE"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("127.0.0.1:1"), std::string::npos) << r.err;
  }
  const RunResult env = RunProcess(kCalibctl, {"--timeout", "1", "sessions", "list"},
                                   {{"CALIB_SERVER", "127.0.0.1:1"}});
  EXPECT_EQ(env.exit_code, 1);
  EXPECT_NE(env.err.find("127.0.0.1:1"), std::string::npos) << env.err;
}

}  // namespace
}  // namespace calib
