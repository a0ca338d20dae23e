// calib::sim scanner: a synthetic structured-light scanner that renders cube-corner jigs.
//
// The scanner sits at the origin of the scanner frame and looks along +z. It samples the
// visible surfaces of the scene (the jigs' three faces; optionally a flange disc behind
// each jig and a background wall) at a given areal density, keeps only points whose
// surface faces the scanner and that are not hidden by another surface, adds Gaussian
// noise along the viewing ray, and adds outliers uniformly in the jig's bounding box.
// Everything is deterministic for a given seed; the renderer is thread-safe (no shared
// state).
#ifndef CALIB_SIM_SCANNER_H_
#define CALIB_SIM_SCANNER_H_

#include <cstdint>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "calib/cloud/point_cloud.h"
#include "calib/feature/jig.h"

namespace calib::sim {

// Labels of rendered points (ground truth for tests).
enum PointLabel : std::int8_t {
  kLabelOutlier = -1,
  kLabelFace0 = 0,  // jig face x = 0 (jig frame)
  kLabelFace1 = 1,  // y = 0
  kLabelFace2 = 2,  // z = 0
  kLabelFlange = 3,
  kLabelBackground = 4,
};

struct ScanOptions {
  // Sampling. If target_points > 0 it wins: the density is chosen so that the jig's
  // three faces together get about that many points (before occlusion/holes).
  double density_pts_per_mm2 = 4.0;
  std::size_t target_points = 0;

  double noise_sigma_mm = 0.02;   // Gaussian, along the viewing ray
  double outlier_fraction = 0.0;  // outliers added, as a fraction of surface points

  // Clutter.
  bool flange_plate = false;       // a disc behind each jig, in its base plane
  double flange_radius_mm = 60.0;  // disc radius (centred on the base's centroid)
  double flange_offset_mm = 5.0;   // disc distance behind the base plane
  bool background_wall = false;    // a plane z = background_z_mm, facing the scanner
  double background_z_mm = 900.0;
  double background_half_size_mm = 150.0;

  // Missing data: `holes` random discs of radius hole_radius_mm removed from the faces.
  int holes = 0;
  double hole_radius_mm = 4.0;
  // Faces not rendered at all (bit j set: face j hidden), e.g. to make a two-face scan.
  unsigned hidden_faces_mask = 0;

  std::uint64_t seed = 1;

  // InvalidArgument naming the field when an option is out of range.
  absl::Status Validate() const;
};

struct RenderedScan {
  cloud::PointCloud cloud;
  std::vector<std::int8_t> labels;  // one PointLabel per point
};

// Renders the jigs (usually one) at the given poses. InvalidArgument for bad options or
// an empty jig list.
//
// What is rendered, per jig k:
//  - Faces: each face j is sampled uniformly with a fixed count round(density * L^2 / 2),
//    unless hidden by hidden_faces_mask or back-facing (outward normal . apex >= 0, which
//    includes edge-on). A sample is dropped when it falls in a hole (holes are per jig,
//    centres uniform over the three faces, a hole removes points of its own face only) or
//    when the segment from the scanner to it meets another primitive: the solid
//    tetrahedron of another jig, any flange disc, or the background wall.
//  - Flange (flange_plate): a disc of flange_radius_mm centred on the jig axis,
//    flange_offset_mm beyond the base plane x + y + z = L, parallel to it, sampled at the
//    same density, facing the scanner only if its apex-side normal does, occluded by the
//    jig itself and all other primitives.
//  - Outliers: round(outlier_fraction * (face + flange points kept for this jig)) points
//    uniform in the jig's axis-aligned bounding box (scanner frame) inflated by 0.1 L on
//    each side; no noise, no occlusion.
//  - Surface points behind the scanner (z <= 0) are never rendered.
//  - Every surface point gets Gaussian noise of noise_sigma_mm along its unit viewing ray.
// Then the background wall (background_wall), occluded by the jigs and discs.
//
// Order: jig 0's face 0, 1, 2 points, its flange points, its outliers, then jig 1..., then
// the wall. Each component draws from its own std::mt19937_64 stream derived from
// (seed, jig index, component), and each sample consumes its draws whether or not it is
// kept; so turning clutter on or off leaves the surviving face points bit-identical, and
// a noise-free render gives the exact surface point of every noisy point.
// A scene that would sample more than 50M points is rejected (InvalidArgument).
absl::StatusOr<RenderedScan> RenderScan(const feature::CubeCornerJig& jig,
                                        const std::vector<feature::JigPose>& poses,
                                        const ScanOptions& options);

// The areal density RenderScan samples at: options.density_pts_per_mm2, or, when
// options.target_points > 0, target_points / (1.5 L^2) (the three faces' total area).
// Every surface (faces, flange disc, wall) is sampled at this density with a fixed count
// round(density * area) per surface before holes and occlusion remove points.
double EffectiveDensityPtsPerMm2(const feature::CubeCornerJig& jig, const ScanOptions& options);

// A jig pose that faces the scanner: the apex at `apex_mm`, the jig's symmetry axis
// (1,1,1)/sqrt(3) (apex -> base) pointing away from the scanner, tilted by
// `tilt_deg` about a random axis and spun by `spin_deg` about the symmetry axis.
//
// Precisely: R = Tilt * Spin * R0, where R0 is the smallest rotation taking (1,1,1)/sqrt(3)
// to v = apex_mm / |apex_mm| (v = +z when apex_mm is zero), Spin is the rotation by
// spin_deg about v, and Tilt the rotation by tilt_deg about an axis perpendicular to v at
// an angle drawn from `seed`. With tilt 0 the three faces make the same angle,
// acos(1/sqrt(3)) = 54.7 degrees, with the viewing ray; a tilt below that keeps all three
// faces visible. Non-finite angles are treated as 0.
feature::JigPose FacingPose(const Eigen::Vector3d& apex_mm, double tilt_deg, double spin_deg,
                            std::uint64_t seed);

}  // namespace calib::sim

#endif  // CALIB_SIM_SCANNER_H_
