#include "plane_fit.h"

#include <Eigen/Eigenvalues>

namespace calib::feature::internal {

using Eigen::Matrix3d;
using Eigen::Vector3d;

Pca FitPca(const std::vector<Vector3d>& pts, const std::vector<std::uint32_t>& idx) {
  Pca out;
  const double n = static_cast<double>(idx.size());
  for (const auto i : idx) out.mean += pts[i];
  out.mean /= n;
  Matrix3d cov = Matrix3d::Zero();
  for (const auto i : idx) {
    const Vector3d d = pts[i] - out.mean;
    cov.noalias() += d * d.transpose();
  }
  cov /= n;
  Eigen::SelfAdjointEigenSolver<Matrix3d> es;
  es.computeDirect(cov);
  out.eigenvalues = es.eigenvalues().cwiseMax(0.0);
  out.normal = es.eigenvectors().col(0).normalized();
  return out;
}

void Thin(std::vector<std::uint32_t>* idx, std::size_t cap) {
  if (idx->size() <= cap) return;
  const double step = static_cast<double>(idx->size()) / static_cast<double>(cap);
  for (std::size_t k = 0; k < cap; ++k) {
    (*idx)[k] = (*idx)[static_cast<std::size_t>(static_cast<double>(k) * step)];
  }
  idx->resize(cap);
}

Vector3d TowardsViewpoint(const Vector3d& n, const Vector3d& p, const Vector3d& viewpoint) {
  return n.dot(viewpoint - p) >= 0.0 ? n : Vector3d(-n);
}

}  // namespace calib::feature::internal
