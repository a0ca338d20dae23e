#include "result_figures.h"

#include <Eigen/SVD>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <utility>

#include "calib/base/units.h"

namespace calib::feature::internal {
namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;

// Largest / smallest singular value of the matrix whose rows are the normals.
double ConditionNumber(const std::array<Vector3d, 3>& normals) {
  Matrix3d a;
  for (int k = 0; k < 3; ++k) a.row(k) = normals[static_cast<std::size_t>(k)].transpose();
  const Eigen::JacobiSVD<Matrix3d> svd(a);
  const Vector3d s = svd.singularValues();
  return s[2] > 0.0 ? s[0] / s[2] : std::numeric_limits<double>::infinity();
}

}  // namespace

void CanonicalizeFaces(ApexResult* r) {
  int best = 0;
  for (int k = 1; k < 3; ++k) {
    if (r->rotation(0, k) > r->rotation(0, best)) best = k;
  }
  if (best == 0) return;
  Matrix3d rot;
  std::array<FaceFit, 3> faces;
  for (int k = 0; k < 3; ++k) {
    const int from = (k + best) % 3;
    rot.col(k) = r->rotation.col(from);
    faces[static_cast<std::size_t>(k)] = r->faces[static_cast<std::size_t>(from)];
  }
  r->rotation = rot;
  r->faces = faces;
}

void FillFaceAngles(ApexResult* r) {
  static constexpr std::array<std::pair<int, int>, 3> kPairs = {{{0, 1}, {1, 2}, {0, 2}}};
  std::array<Vector3d, 3> normals;
  for (int k = 0; k < 3; ++k) {
    normals[static_cast<std::size_t>(k)] = r->faces[static_cast<std::size_t>(k)].normal;
  }
  r->orthogonality_error_deg = 0.0;
  for (std::size_t k = 0; k < 3; ++k) {
    const double c = std::clamp(normals[static_cast<std::size_t>(kPairs[k].first)].dot(
                                    normals[static_cast<std::size_t>(kPairs[k].second)]),
                                -1.0, 1.0);
    r->face_angles_deg[k] = std::acos(c) * kRadToDeg;
    r->orthogonality_error_deg =
        std::max(r->orthogonality_error_deg, std::abs(r->face_angles_deg[k] - 90.0));
  }
  r->condition_number = ConditionNumber(normals);
}

}  // namespace calib::feature::internal
