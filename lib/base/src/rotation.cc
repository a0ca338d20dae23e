#include "calib/base/rotation.h"

#include <Eigen/LU>
#include <Eigen/SVD>

namespace calib::base {

using Eigen::Matrix3d;
using Eigen::Vector3d;

Matrix3d Skew(const Vector3d& v) {
  Matrix3d s;
  s << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return s;
}

Vector3d RotationVector(const Matrix3d& r) {
  const Eigen::AngleAxisd aa(r);
  return aa.axis() * aa.angle();
}

Matrix3d NearestRotation(const Matrix3d& m) {
  const Eigen::JacobiSVD<Matrix3d> svd(m, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Matrix3d d = Matrix3d::Identity();
  if ((svd.matrixU() * svd.matrixV().transpose()).determinant() < 0.0) d(2, 2) = -1.0;
  return svd.matrixU() * d * svd.matrixV().transpose();
}

Eigen::Isometry3d LookAlongFrame(const Vector3d& origin, const Vector3d& view) {
  const Vector3d z = view.normalized();
  Vector3d x = Vector3d::UnitZ().cross(z);
  if (x.norm() < 1e-6) x = Vector3d::UnitX() - Vector3d::UnitX().dot(z) * z;
  x.normalize();
  Eigen::Isometry3d frame = Eigen::Isometry3d::Identity();
  frame.linear().col(0) = x;
  frame.linear().col(1) = z.cross(x);
  frame.linear().col(2) = z;
  frame.translation() = origin;
  return frame;
}

}  // namespace calib::base
