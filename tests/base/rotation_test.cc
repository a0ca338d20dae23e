// The rotation helpers against independent computations: the cross product, Eigen's
// angle-axis exponential, an SVD-free construction of the nearest rotation.
#include "calib/base/rotation.h"

#include <gtest/gtest.h>

#include <Eigen/LU>
#include <cmath>
#include <numbers>
#include <random>

#include "calib/base/random.h"

namespace calib::base {
namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;

Matrix3d Exp(const Vector3d& v) {
  return v.norm() == 0 ? Matrix3d::Identity()
                       : Eigen::AngleAxisd(v.norm(), v.normalized()).toRotationMatrix();
}

TEST(Skew, IsTheCrossProduct) {
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> u(-10, 10);
  for (int i = 0; i < 20; ++i) {
    const Vector3d v = DrawVector3(u, rng), w = DrawVector3(u, rng);
    EXPECT_LT((Skew(v) * w - v.cross(w)).norm(), 1e-12);
  }
}

TEST(RotationVector, InvertsTheExponential) {
  std::mt19937_64 rng(2);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int i = 0; i < 50; ++i) {
    // Angles up to 0.99 pi (at pi the axis sign is not unique).
    const Vector3d v =
        DrawVector3(u, rng).normalized() * (0.99 * std::numbers::pi * std::abs(u(rng)));
    EXPECT_LT((RotationVector(Exp(v)) - v).norm(), 1e-9) << v.transpose();
  }
  EXPECT_EQ(RotationVector(Matrix3d::Identity()), Vector3d::Zero());
}

TEST(NearestRotation, RecoversTheRotationOfAStretchedRotation) {
  // m = R * S with S symmetric positive definite: the polar decomposition's rotation R is
  // the nearest rotation to m.
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int i = 0; i < 20; ++i) {
    const Matrix3d r = Exp(DrawVector3(u, rng) * 2);
    Eigen::Matrix3d a = Eigen::Matrix3d::NullaryExpr([&] { return 0.2 * u(rng); });
    const Matrix3d s = Matrix3d::Identity() + a * a.transpose();
    EXPECT_LT((NearestRotation(r * s) - r).norm(), 1e-9);
  }
}

TEST(NearestRotation, OfAReflectionIsAProperRotation) {
  Matrix3d m = Matrix3d::Identity();
  m(0, 0) = -1;  // a mirror: det -1
  const Matrix3d r = NearestRotation(m);
  EXPECT_NEAR(r.determinant(), 1.0, 1e-12);
  EXPECT_LT((r.transpose() * r - Matrix3d::Identity()).norm(), 1e-12);
}

TEST(LookAlongFrame, PointsZAlongTheViewWithAHorizontalX) {
  const Vector3d origin(100, -200, 300);
  const Vector3d view(1, 2, -0.5);
  const Eigen::Isometry3d f = LookAlongFrame(origin, view);
  EXPECT_LT((f.translation() - origin).norm(), 1e-12);
  EXPECT_LT((f.linear().col(2) - view.normalized()).norm(), 1e-12);
  EXPECT_NEAR(f.linear().col(0).z(), 0.0, 1e-12);  // x horizontal
  EXPECT_LT((f.linear().transpose() * f.linear() - Matrix3d::Identity()).norm(), 1e-12);
  EXPECT_NEAR(f.linear().determinant(), 1.0, 1e-12);
  // A point 10 along the view, seen from the frame, is on its z axis.
  EXPECT_LT((f.inverse() * (origin + 10 * view.normalized()) - Vector3d(0, 0, 10)).norm(), 1e-9);
}

TEST(LookAlongFrame, AVerticalViewTakesTheWorldXAxis) {
  const Eigen::Isometry3d down = LookAlongFrame(Vector3d(0, 0, 1500), Vector3d(0, 0, -3));
  EXPECT_LT((down.linear().col(0) - Vector3d::UnitX()).norm(), 1e-12);
  EXPECT_LT((down.linear().col(2) + Vector3d::UnitZ()).norm(), 1e-12);
  EXPECT_NEAR(down.linear().determinant(), 1.0, 1e-12);
}

}  // namespace
}  // namespace calib::base
