// Stage 4 of both strategies: the jig's corner among the plane groups.
#ifndef CALIB_FEATURE_SRC_CORNER_SEARCH_H_
#define CALIB_FEATURE_SRC_CORNER_SEARCH_H_

#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <vector>

#include "absl/status/statusor.h"
#include "calib/feature/apex.h"
#include "plane_clustering.h"

namespace calib::feature::internal {

// A convex trirectangular corner formed by three plane groups.
struct Corner {
  Eigen::Vector3d apex;       // Eq. 2 on the three group planes, centred frame (mm)
  std::array<int, 3> groups;  // group indices, ordered so that [-n0 -n1 -n2] is proper
  int support = 0;            // samples of the three groups
};

// The matrix whose column j is minus the normal of the corner's group j (the jig axes of
// the hypothesis; not exactly orthonormal).
Eigen::Matrix3d CornerAxes(const Corner& corner, const std::vector<PlaneGroup>& groups);

// Solves Eq. 2 for three planes given by a normal n[k] and a point p[k] each. False when
// the planes do not meet in one point.
bool IntersectPlanes(const std::array<Eigen::Vector3d, 3>& n,
                     const std::array<Eigen::Vector3d, 3>& p, Eigen::Vector3d* apex);

// The convex trirectangular corners of jig size among groups[candidates[...]]: normals
// pairwise perpendicular within perpendicular_deg, and each group's centroid, in the
// candidate jig frame, inside its face's triangle (within max(edge_margin_mm, 5 % of the
// leg) of it, and at most a leg plus that slack from the apex). Best support first;
// corners closer than half a leg to a better one are dropped.
std::vector<Corner> FindCorners(const std::vector<PlaneGroup>& groups,
                                const std::vector<int>& candidates, const ApexOptions& options);

// The corner of the jig: the best of FindCorners over the (at most 40) groups with at
// least min_group_support samples, largest first. `num_samples` (the number of plane
// samples drawn) and `centre` (the centred frame's origin, scanner frame) only go into
// the messages.
//
// Errors:
//  * FailedPrecondition "only two perpendicular faces found ...": no corner, but two
//    perpendicular candidate groups within 1.5 legs of each other.
//  * NotFound "no cube-corner jig found: ...": no corner otherwise.
//  * FailedPrecondition "several candidate corners: ...": the second-best corner has at
//    least ambiguity_ratio of the best one's support.
absl::StatusOr<Corner> FindJigCorner(const std::vector<PlaneGroup>& groups, std::size_t num_samples,
                                     const Eigen::Vector3d& centre, const ApexOptions& options);

}  // namespace calib::feature::internal

#endif  // CALIB_FEATURE_SRC_CORNER_SEARCH_H_
