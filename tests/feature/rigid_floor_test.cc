// The tighter floor: the rigid-jig least-squares fit on the simulator's TRUE face labels,
// computed here independently of the estimator (Ceres, per-point residuals, angle-axis
// parametrisation, automatic derivatives; the estimator uses per-face moments, an SO(3)
// increment and analytic Gauss-Newton). The refined estimator, which selects its own
// inliers, must come within 1.5x of this floor, and the two fits must agree closely.
#include <ceres/ceres.h>
#include <ceres/rotation.h>
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "calib/feature/apex.h"
#include "calib/sim/scanner.h"

namespace calib::feature {
namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;

// Residual of point p (relative to the reference apex) on face j: e_j . R^T (p - a).
struct FaceResidual {
  FaceResidual(const Vector3d& p, int j) : p_(p), j_(j) {}
  template <typename T>
  bool operator()(const T* const w, const T* const a, T* r) const {
    const T d[3] = {T(p_.x()) - a[0], T(p_.y()) - a[1], T(p_.z()) - a[2]};
    T q[3];
    ceres::AngleAxisRotatePoint(w, d, q);  // w parametrises R^T
    r[0] = q[j_];
    return true;
  }
  Vector3d p_;
  int j_;
};

// Rigid-jig LS on the true labels; returns the apex (scanner frame).
Vector3d RigidFloor(const sim::RenderedScan& scan, const JigPose& truth) {
  const Matrix3d rt = truth.rotation.transpose();
  const Eigen::AngleAxisd aa(rt);
  double w[3] = {aa.angle() * aa.axis().x(), aa.angle() * aa.axis().y(),
                 aa.angle() * aa.axis().z()};
  double a[3] = {0.0, 0.0, 0.0};  // relative to the true apex
  ceres::Problem problem;
  for (std::size_t i = 0; i < scan.labels.size(); ++i) {
    const int j = scan.labels[i];
    if (j < 0 || j > 2) continue;
    const Vector3d p = scan.cloud.points[i].cast<double>() - truth.apex_mm;
    problem.AddResidualBlock(
        new ceres::AutoDiffCostFunction<FaceResidual, 1, 3, 3>(new FaceResidual(p, j)), nullptr, w,
        a);
  }
  ceres::Solver::Options options;
  options.linear_solver_type = ceres::DENSE_QR;
  options.function_tolerance = 1e-14;
  options.parameter_tolerance = 1e-14;
  options.gradient_tolerance = 1e-14;
  options.max_num_iterations = 50;
  ceres::Solver::Summary summary;
  ceres::Solve(options, &problem, &summary);
  EXPECT_TRUE(summary.IsSolutionUsable()) << summary.BriefReport();
  return truth.apex_mm + Vector3d(a[0], a[1], a[2]);
}

TEST(RigidFloorTest, RefinedWithinOneAndAHalfOfTheRigidFloor) {
  const CubeCornerJig jig;
  for (const bool cluttered : {false, true}) {
    double ss_ours = 0.0, ss_floor = 0.0, max_gap = 0.0;
    const int seeds = 10;
    for (int s = 1; s <= seeds; ++s) {
      std::mt19937_64 rng(static_cast<std::uint64_t>(s) * 104729);
      std::uniform_real_distribution<double> xy(-80.0, 80.0), z(650.0, 760.0), tilt(0.0, 25.0),
          spin(0.0, 360.0);
      const JigPose pose = sim::FacingPose(Vector3d(xy(rng), xy(rng), z(rng)), tilt(rng), spin(rng),
                                           static_cast<std::uint64_t>(s));
      sim::ScanOptions so;
      so.target_points = 30000;
      so.noise_sigma_mm = 0.02;
      so.seed = static_cast<std::uint64_t>(s) + 500;
      so.outlier_fraction = cluttered ? 0.05 : 0.0;
      so.flange_plate = cluttered;
      const absl::StatusOr<sim::RenderedScan> scan = sim::RenderScan(jig, {pose}, so);
      ASSERT_TRUE(scan.ok()) << scan.status();
      const absl::StatusOr<ApexResult> r = EstimateApex(scan->cloud, ApexOptions{});
      ASSERT_TRUE(r.ok()) << r.status();
      const Vector3d floor = RigidFloor(*scan, pose);
      ss_ours += (r->apex_mm - pose.apex_mm).squaredNorm();
      ss_floor += (floor - pose.apex_mm).squaredNorm();
      max_gap = std::max(max_gap, (r->apex_mm - floor).norm());
    }
    const double rms_ours = std::sqrt(ss_ours / seeds);
    const double rms_floor = std::sqrt(ss_floor / seeds);
    std::printf(
        "%s: ours rms %.3f um, rigid floor on true labels rms %.3f um, largest "
        "|ours - floor| %.3f um\n",
        cluttered ? "cluttered" : "clean", rms_ours * 1e3, rms_floor * 1e3, max_gap * 1e3);
    EXPECT_LE(rms_ours, 1.5 * rms_floor);
    // Own inliers vs true labels: the same points up to the band's edges and a few
    // outliers inside the band, so the two fits nearly coincide.
    EXPECT_LT(max_gap, 0.5 * rms_floor + 1e-5);
  }
}

}  // namespace
}  // namespace calib::feature
