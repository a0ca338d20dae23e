#include "corner_search.h"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <string>
#include <utility>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "calib/base/units.h"

namespace calib::feature::internal {
namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;

std::string Vec(const Vector3d& v) {
  return absl::StrFormat("(%.3f, %.3f, %.3f)", v.x(), v.y(), v.z());
}

}  // namespace

Matrix3d CornerAxes(const Corner& corner, const std::vector<PlaneGroup>& groups) {
  Matrix3d axes;
  for (int j = 0; j < 3; ++j) {
    axes.col(j) =
        -groups[static_cast<std::size_t>(corner.groups[static_cast<std::size_t>(j)])].normal;
  }
  return axes;
}

// Solves Eq. 2 for three planes (normal, point on plane).
bool IntersectPlanes(const std::array<Vector3d, 3>& n, const std::array<Vector3d, 3>& p,
                     Vector3d* apex) {
  Matrix3d a;
  Vector3d b;
  for (int k = 0; k < 3; ++k) {
    a.row(k) = n[static_cast<std::size_t>(k)].transpose();
    b[k] = n[static_cast<std::size_t>(k)].dot(p[static_cast<std::size_t>(k)]);
  }
  const Eigen::FullPivLU<Matrix3d> lu(a);
  if (!lu.isInvertible()) return false;
  *apex = lu.solve(b);
  return apex->allFinite();
}

// Finds the convex trirectangular corners among the groups, best support first, merged
// when closer than half a leg.
std::vector<Corner> FindCorners(const std::vector<PlaneGroup>& groups,
                                const std::vector<int>& candidates, const ApexOptions& o) {
  const double sin_perp = std::sin(o.perpendicular_deg * kDegToRad);
  const double leg = o.jig.leg_length_mm;
  const double slack = std::max(o.edge_margin_mm, 0.05 * leg);
  std::vector<Corner> corners;
  const std::size_t m = candidates.size();
  for (std::size_t a = 0; a < m; ++a) {
    for (std::size_t b = a + 1; b < m; ++b) {
      const PlaneGroup& ga = groups[static_cast<std::size_t>(candidates[a])];
      const PlaneGroup& gb = groups[static_cast<std::size_t>(candidates[b])];
      if (std::abs(ga.normal.dot(gb.normal)) > sin_perp) continue;
      for (std::size_t c = b + 1; c < m; ++c) {
        const PlaneGroup& gc = groups[static_cast<std::size_t>(candidates[c])];
        if (std::abs(ga.normal.dot(gc.normal)) > sin_perp ||
            std::abs(gb.normal.dot(gc.normal)) > sin_perp) {
          continue;
        }
        std::array<int, 3> idx = {candidates[a], candidates[b], candidates[c]};
        std::array<Vector3d, 3> n = {ga.normal, gb.normal, gc.normal};
        std::array<Vector3d, 3> p = {ga.centroid, gb.centroid, gc.centroid};
        Matrix3d axes;
        for (int k = 0; k < 3; ++k) axes.col(k) = -n[static_cast<std::size_t>(k)];
        if (axes.determinant() < 0.0) {
          std::swap(idx[1], idx[2]);
          std::swap(n[1], n[2]);
          std::swap(p[1], p[2]);
          axes.col(1).swap(axes.col(2));
        }
        Vector3d apex;
        if (!IntersectPlanes(n, p, &apex)) continue;
        // Near each other and convex: each face's centroid, in jig coordinates, lies
        // inside the face's triangle (positive along the two other axes, within a leg).
        bool ok = true;
        for (int j = 0; j < 3 && ok; ++j) {
          const Vector3d q = axes.transpose() * (p[static_cast<std::size_t>(j)] - apex);
          if (q.norm() > leg + slack) ok = false;
          for (int k = 0; k < 3 && ok; ++k) {
            if (k == j) continue;
            if (q[k] < -slack || q[k] > leg + slack) ok = false;
          }
        }
        if (!ok) continue;
        corners.push_back(Corner{apex, idx, ga.support + gb.support + gc.support});
      }
    }
  }
  std::stable_sort(corners.begin(), corners.end(),
                   [](const Corner& x, const Corner& y) { return x.support > y.support; });
  std::vector<Corner> merged;
  for (const Corner& c : corners) {
    bool dup = false;
    for (const Corner& kept : merged) {
      if ((kept.apex - c.apex).norm() < 0.5 * leg) dup = true;
    }
    if (!dup) merged.push_back(c);
  }
  return merged;
}

absl::StatusOr<Corner> FindJigCorner(const std::vector<PlaneGroup>& groups, std::size_t num_samples,
                                     const Vector3d& centre, const ApexOptions& options) {
  const ApexOptions& o = options;
  const double leg = o.jig.leg_length_mm;
  std::vector<int> candidates;
  for (std::size_t g = 0; g < groups.size(); ++g) {
    if (groups[g].support >= o.min_group_support) candidates.push_back(static_cast<int>(g));
  }
  std::stable_sort(candidates.begin(), candidates.end(), [&](int x, int y) {
    return groups[static_cast<std::size_t>(x)].support >
           groups[static_cast<std::size_t>(y)].support;
  });
  if (candidates.size() > 40) candidates.resize(40);

  const std::vector<Corner> corners = FindCorners(groups, candidates, o);
  if (corners.empty()) {
    // Two perpendicular faces near each other: the third face is missing.
    const double sin_perp = std::sin(o.perpendicular_deg * kDegToRad);
    for (std::size_t a = 0; a < candidates.size(); ++a) {
      for (std::size_t b = a + 1; b < candidates.size(); ++b) {
        const PlaneGroup& ga = groups[static_cast<std::size_t>(candidates[a])];
        const PlaneGroup& gb = groups[static_cast<std::size_t>(candidates[b])];
        if (std::abs(ga.normal.dot(gb.normal)) <= sin_perp &&
            (ga.centroid - gb.centroid).norm() <= 1.5 * leg) {
          return absl::FailedPreconditionError(absl::StrFormat(
              "only two perpendicular faces found (near %s mm, %d and %d samples) and no "
              "third face perpendicular to both: all three faces of the jig must be "
              "visible to the scanner",
              Vec(0.5 * (ga.centroid + gb.centroid) + centre), ga.support, gb.support));
        }
      }
    }
    return absl::NotFoundError(absl::StrCat(
        "no cube-corner jig found: ", num_samples, " planar samples formed ", groups.size(),
        " plane groups, ", candidates.size(), " with at least ", o.min_group_support,
        " samples, and no three of them are mutually perpendicular (within ", o.perpendicular_deg,
        " deg) and meet in a convex corner within the jig's size (leg ", leg, " mm)"));
  }
  if (corners.size() > 1 && static_cast<double>(corners[1].support) >=
                                o.ambiguity_ratio * static_cast<double>(corners[0].support)) {
    return absl::FailedPreconditionError(absl::StrFormat(
        "several candidate corners: %d convex trirectangular corners, the best two at %s mm "
        "(%d samples) and %s mm (%d samples), %.1f mm apart; the scan must contain exactly "
        "one jig (crop it, or raise ambiguity_ratio %.2f above the second/best support ratio to "
        "accept the strongest)",
        static_cast<int>(corners.size()), Vec(corners[0].apex + centre), corners[0].support,
        Vec(corners[1].apex + centre), corners[1].support,
        (corners[0].apex - corners[1].apex).norm(), o.ambiguity_ratio));
  }
  return corners[0];
}

}  // namespace calib::feature::internal
