#include "rigid_fit.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <algorithm>

#include "calib/base/rotation.h"

namespace calib::feature::internal {

using Eigen::Matrix3d;
using Eigen::Matrix4d;
using Eigen::Vector3d;
using Eigen::Vector4d;

void RigidFit(const std::array<FaceMoments, 3>& faces, Vector3d* a, Matrix3d* r) {
  for (int iter = 0; iter < 20; ++iter) {
    Eigen::Matrix<double, 6, 6> h = Eigen::Matrix<double, 6, 6>::Zero();
    Eigen::Matrix<double, 6, 1> g = Eigen::Matrix<double, 6, 1>::Zero();
    for (int j = 0; j < 3; ++j) {
      const Vector3d e = Vector3d::Unit(j);
      const Vector3d n = *r * e;
      Vector4d v;
      v << n, -n.dot(*a);
      const Matrix3d dn_dw = -(*r) * base::Skew(e);
      Eigen::Matrix<double, 4, 6> jac = Eigen::Matrix<double, 4, 6>::Zero();
      jac.block<1, 3>(3, 0) = -n.transpose();
      jac.block<3, 3>(0, 3) = dn_dw;
      jac.block<1, 3>(3, 3) = -a->transpose() * dn_dw;
      const Matrix4d& m = faces[static_cast<std::size_t>(j)].m;
      h.noalias() += jac.transpose() * m * jac;
      g.noalias() += jac.transpose() * m * v;
    }
    const Eigen::Matrix<double, 6, 1> step = h.ldlt().solve(-g);
    if (!step.allFinite()) return;
    *a += step.head<3>();
    const Vector3d w = step.tail<3>();
    if (w.norm() > 0.0) *r = *r * Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix();
    *r = base::NearestRotation(*r);
    if (step.head<3>().norm() < 1e-10 && w.norm() < 1e-12) break;
  }
}

double RigidRms(const FaceMoments& fm, const Vector3d& a, const Matrix3d& r, int j) {
  const double n_pts = fm.m(3, 3);
  if (n_pts <= 0.0) return 0.0;
  const Vector3d n = r.col(j);
  Vector4d v;
  v << n, -n.dot(a);
  return std::sqrt(std::max(0.0, v.dot(fm.m * v)) / n_pts);
}

void FreePlane(const FaceMoments& fm, const Vector3d& outward, Vector3d* normal,
               Vector3d* centroid) {
  const double n_pts = fm.m(3, 3);
  const Vector3d mean = fm.m.block<3, 1>(0, 3) / n_pts;
  const Matrix3d cov = fm.m.block<3, 3>(0, 0) / n_pts - mean * mean.transpose();
  const Eigen::SelfAdjointEigenSolver<Matrix3d> es(cov);
  Vector3d n = es.eigenvectors().col(0).normalized();
  if (n.dot(outward) < 0.0) n = -n;
  *normal = n;
  *centroid = mean;
}

}  // namespace calib::feature::internal
