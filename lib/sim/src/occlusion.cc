// Segment tests of the scene primitives. See occlusion.h.
#include "occlusion.h"

#include <algorithm>
#include <cmath>

namespace calib::sim::internal {
namespace {

using Eigen::Vector3d;

// A ray that reaches a primitive before this fraction of its length is occluded; the
// margin keeps a surface point from occluding itself (0.7 um at 700 mm).
constexpr double kOcclusionTMax = 1.0 - 1e-9;

// Does the segment from the origin to p (t in [0, kOcclusionTMax]) meet the solid
// tetrahedron {x, y, z >= 0, x + y + z <= L} of the jig?
bool SegmentHitsTetra(const PlacedJig& jig, const Vector3d& p) {
  // Quick reject: distance from the sphere centre to the segment.
  const double pp = p.squaredNorm();
  double t_closest = pp > 0 ? jig.sphere_centre.dot(p) / pp : 0.0;
  t_closest = std::clamp(t_closest, 0.0, 1.0);
  if ((t_closest * p - jig.sphere_centre).squaredNorm() > jig.sphere_radius2) return false;

  const Vector3d& o = jig.origin_jig;
  const Vector3d d = jig.rotation_t * p;
  double t0 = 0.0;
  double t1 = kOcclusionTMax;
  // Half-space a . x <= c  <=>  a.o + t a.d <= c.
  auto clip = [&](double ao, double ad, double c) {
    if (std::abs(ad) < 1e-300) return ao <= c;
    const double t = (c - ao) / ad;
    if (ad > 0) {
      t1 = std::min(t1, t);
    } else {
      t0 = std::max(t0, t);
    }
    return t0 < t1;
  };
  return clip(-o.x(), -d.x(), 0.0) && clip(-o.y(), -d.y(), 0.0) && clip(-o.z(), -d.z(), 0.0) &&
         clip(o.sum(), d.sum(), jig.leg) && t0 < t1;
}

bool SegmentHitsDisc(const PlacedJig& jig, const Vector3d& p) {
  const double np = jig.flange_normal.dot(p);
  if (std::abs(np) < 1e-300) return false;
  const double t = jig.flange_normal.dot(jig.flange_centre) / np;
  if (!(t > 0.0 && t < kOcclusionTMax)) return false;
  return (t * p - jig.flange_centre).squaredNorm() <= jig.flange_radius * jig.flange_radius;
}

bool SegmentHitsWall(const Wall& wall, const Vector3d& p) {
  if (!wall.enabled || p.z() <= 0.0) return false;
  const double t = wall.z / p.z();
  if (!(t > 0.0 && t < kOcclusionTMax)) return false;
  return std::abs(t * p.x()) <= wall.half && std::abs(t * p.y()) <= wall.half;
}

}  // namespace

PlacedJig PlaceJig(const feature::JigPose& pose, double leg, const ScanOptions& options) {
  PlacedJig pj;
  pj.apex = pose.apex_mm;
  pj.rotation = pose.rotation;
  pj.rotation_t = pj.rotation.transpose();
  pj.origin_jig = pj.rotation_t * (-pj.apex);
  pj.leg = leg;
  pj.sphere_centre = pj.apex + pj.rotation * (Vector3d::Constant(leg / 4.0));
  // Farthest vertex from the centroid (L/4,L/4,L/4): a leg vertex, |(3L/4, -L/4, -L/4)|.
  const double r = leg * std::sqrt(11.0) / 4.0 * (1.0 + 1e-9) + 1e-9;
  pj.sphere_radius2 = r * r;
  if (options.flange_plate) {
    pj.has_flange = true;
    const Vector3d axis = pj.rotation * Vector3d::Ones().normalized();  // apex -> base
    pj.flange_centre = pj.apex + (leg / std::sqrt(3.0) + options.flange_offset_mm) * axis;
    pj.flange_normal = -axis;  // towards the apex side
    pj.flange_u = pj.rotation * Vector3d(1, -1, 0).normalized();
    pj.flange_v = axis.cross(pj.flange_u);
    pj.flange_radius = options.flange_radius_mm;
  }
  return pj;
}

bool Occluded(const std::vector<PlacedJig>& jigs, const Wall& wall, const Owner& owner,
              const Vector3d& p) {
  for (int k = 0; k < static_cast<int>(jigs.size()); ++k) {
    const PlacedJig& jig = jigs[k];
    const bool own = k == owner.jig;
    if (!(own && !owner.is_flange) && SegmentHitsTetra(jig, p)) return true;
    if (jig.has_flange && !(own && owner.is_flange) && SegmentHitsDisc(jig, p)) return true;
  }
  if (owner.jig >= 0 && SegmentHitsWall(wall, p)) return true;
  return false;
}

}  // namespace calib::sim::internal
