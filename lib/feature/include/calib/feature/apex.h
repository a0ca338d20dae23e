// calib::feature apex estimation: the apex and orientation of a cube-corner jig in a scan.
//
// Given a point cloud in the scanner frame (millimetres) that contains one cube-corner jig
// (see jig.h), EstimateApex finds the jig's three mutually perpendicular faces, returns the
// apex (the point where they meet) and the jig's orientation, together with quality
// figures, or a clear failure reason. It never returns a silently bad answer: every result
// has passed the quality gates of ApexOptions.
//
// Two strategies are available:
//
//  * ApexStrategy::kPaper follows the source paper (docs/method.md, section 2) faithfully:
//    4-point local sample sets (a seed point and 3 neighbours within `sample_radius_mm`),
//    per-point PCA normals of the sampled points only, the spread / normal-agreement /
//    coplanarity filters, incremental plane clustering with the parallel / in-plane /
//    height tests, the mutually perpendicular triple of plane groups near each other, and
//    the intersection of the three group planes (Eq. 2). There is no refit: the answer is
//    only as accurate as the running means of the sample sets (tens of micrometres).
//
//  * ApexStrategy::kRefined (the default) draws plane hypotheses from local patches of a
//    random subsample, clusters them with the same rules, and picks the same kind of
//    triple. It then re-selects each face's inliers from the FULL cloud (a band around
//    the face, inside the face's triangle, on the correct side of the other two faces),
//    and fits the jig as one rigid body (apex + rotation: 6 unknowns, the three faces
//    exactly orthogonal by construction) by Gauss-Newton on the point-to-face distances,
//    in double precision, narrowing the band and repeating until the pose is stable
//    (typically 3 or 4 passes). On large clouds the first passes use every k-th point and
//    only the last one or two read the full cloud. Its accuracy is at the least-squares floor
//    (sigma / sqrt(points per face)): well under a micrometre for typical scans.
//
// Both strategies draw their samples from a random subsample of at most
// `sample_cloud_points` points, so the hypothesis cost does not grow with the scan size.
//
// Thread safety: EstimateApex has no global or static mutable state; it may be called from
// several threads at once (on the same or different clouds).
//
// Determinism: for the same cloud, options and seed, the result is bit-for-bit identical.
//
// Example:
//
//   calib::feature::ApexOptions options;
//   options.jig.leg_length_mm = 50.0;
//   absl::StatusOr<calib::feature::ApexResult> result =
//       calib::feature::EstimateApex(cloud, options);
//   if (!result.ok()) { /* result.status().message() says why, with numbers */ }
//   Eigen::Vector3d apex = result->apex_mm;
#ifndef CALIB_FEATURE_APEX_H_
#define CALIB_FEATURE_APEX_H_

#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "calib/cloud/point_cloud.h"
#include "calib/feature/jig.h"

namespace calib::feature {

enum class ApexStrategy {
  kRefined,  // default: sampling + full-cloud inlier re-selection + rigid-jig fit
  kPaper,    // the paper's algorithm, no refit
};

// "refined" or "paper".
std::string_view ApexStrategyName(ApexStrategy strategy);

// Parses "refined" or "paper" (the names above). InvalidArgument otherwise.
absl::StatusOr<ApexStrategy> ParseApexStrategy(std::string_view name);

// Options of EstimateApex. The defaults suit a jig with 40-60 mm legs scanned at 0.005 to
// 0.3 mm noise; every length is in millimetres, every angle in degrees.
struct ApexOptions {
  ApexStrategy strategy = ApexStrategy::kRefined;
  CubeCornerJig jig;

  // Seed of every random choice (subsample, sample sets). Same seed, same result.
  std::uint64_t seed = 1;

  // ---------------------------------------------------------------------------------
  // Stage 1, sampling (both strategies).
  // ---------------------------------------------------------------------------------

  // The sample sets are drawn from a random subsample of at most this many cloud points
  // (the whole cloud when it is smaller). Larger: more robust on cluttered scans, slower.
  std::size_t sample_cloud_points = 20000;

  // kPaper: number of 4-point sample sets drawn.
  int num_samples = 4000;

  // kRefined: number of patches (a seed point and its neighbours within
  // sample_radius_mm, fitted by a trimmed PCA) drawn as plane hypotheses, at most. Seeds
  // lying on a plane group that already has 4 x min_group_support patches are skipped
  // and not counted (so a wall or flange does not use up the budget), and drawing stops
  // after 1000 such seeds in a row.
  int num_patches = 1000;

  // R: the 3 other points of a sample set (kPaper), or the points of a patch (kRefined),
  // lie within this radius of the seed point.
  double sample_radius_mm = 4.0;

  // kPaper: radius of the neighbourhood whose PCA gives a sampled point's normal.
  double normal_radius_mm = 3.0;

  // A seed whose neighbourhood (sample or normal radius) holds fewer points than this is
  // skipped (too sparse to estimate a normal).
  int min_neighbours = 8;

  // kPaper, spread filter: the distance of each of the 4 points from the set's centroid
  // must lie in [spread_min_mm, spread_max_mm] (not degenerate, not spanning two faces).
  double spread_min_mm = 0.3;
  double spread_max_mm = 4.0;

  // kPaper, normal-agreement filter (tau_n): every pair of the 4 point normals must agree
  // within this angle: |n_i . n_j| >= cos(tau_n).
  double normal_agreement_deg = 10.0;

  // kPaper, coplanarity filter (tau_t): each of the 4 triangles of the set must have its
  // normal within this angle of the mean point normal.
  double triangle_agreement_deg = 10.0;

  // kRefined: a patch is planar when sqrt(lambda_min / lambda_mid) of its PCA is at most
  // this value (the patch's thickness relative to its extent). Patches straddling an
  // edge of the jig are rejected by it.
  double patch_max_flatness = 0.12;

  // ---------------------------------------------------------------------------------
  // Stage 2, plane clustering (both strategies).
  // ---------------------------------------------------------------------------------

  // tau_p: a sample joins a group only if their normals agree within this angle.
  double parallel_deg = 5.0;

  // In-plane test: the direction v from the group's centroid to the sample's centroid
  // must make an angle within 90 +- in_plane_band_deg with both normals.
  double in_plane_band_deg = 10.0;

  // h_max (Eq. 1): the sample's centroid must lie within this distance of the group's
  // plane.
  double max_height_mm = 1.0;

  // A plane group needs at least this many samples to be a face candidate.
  int min_group_support = 8;

  // tau_perp: the three faces' normals must be pairwise perpendicular within this angle:
  // |n_i . n_j| <= sin(tau_perp).
  double perpendicular_deg = 5.0;

  // Two candidate corners farther apart than half the leg length whose support (samples
  // on their three faces) is at least this fraction of the best one's make the scan
  // ambiguous: FailedPrecondition "several candidate corners".
  double ambiguity_ratio = 0.4;

  // ---------------------------------------------------------------------------------
  // Stage 3, refinement (kRefined only).
  // ---------------------------------------------------------------------------------

  // Half-width of the band around each face plane in which points are taken as that
  // face's inliers on the first full-cloud pass (must cover the hypothesis' error).
  double initial_band_mm = 1.5;

  // On the next passes the band of face j is band_sigmas * (RMS residual of face j),
  // clamped to [min_band_mm, the previous band].
  double band_sigmas = 4.0;
  double min_band_mm = 0.01;

  // Points are taken as face points only inside the face's triangle grown by this margin
  // (and on the correct side of the two other faces, within the band).
  double edge_margin_mm = 1.0;

  // Clouds larger than this are first refined on every k-th point (k = size /
  // coarse_refine_points) until the pose is stable; then one full-resolution pass
  // finishes (two if the first moved the pose by more than 5 % of the band). Smaller
  // clouds are refined at full resolution only.
  std::size_t coarse_refine_points = 100000;

  // Passes (select inliers + rigid fit) per stage, at most; a stage ends earlier when the
  // apex moves less than convergence_mm and the bands no longer narrow.
  int max_refine_iterations = 6;
  double convergence_mm = 1e-4;

  // ---------------------------------------------------------------------------------
  // Quality gates (both strategies). A result failing one is FailedPrecondition.
  // ---------------------------------------------------------------------------------

  // The cloud must hold at least this many points (else InvalidArgument).
  std::size_t min_cloud_points = 50;

  // Each face needs at least this many inlier points (kRefined) or this many sampled
  // points, i.e. 4 per sample set (kPaper).
  std::size_t min_face_points = 100;

  // Largest allowed |angle - 90| between two independently fitted faces.
  double max_orthogonality_error_deg = 1.0;

  // Largest allowed RMS distance of a face's points to the fitted face.
  double max_face_rms_mm = 0.5;

  // InvalidArgument naming the first field out of range.
  absl::Status Validate() const;
};

// One fitted face of the jig.
struct FaceFit {
  // Outward unit normal (pointing away from the solid, i.e. towards the scanner), from an
  // independent least-squares (PCA) plane of this face's points. kPaper: the group's
  // running-mean normal.
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();
  // Centroid of the face's points, scanner frame.
  Eigen::Vector3d centroid_mm = Eigen::Vector3d::Zero();
  // kRefined: inlier points of the face in the full cloud. kPaper: 4 x sample sets.
  std::size_t num_points = 0;
  // RMS distance of those points to the face: kRefined, to the rigid jig's face (the
  // plane through apex_mm with normal -rotation.col(j)); kPaper, to the group's plane.
  double rms_residual_mm = 0.0;
};

struct ApexResult {
  // The apex in the scanner frame. kRefined: from the rigid-jig fit. kPaper: Eq. 2.
  Eigen::Vector3d apex_mm = Eigen::Vector3d::Zero();

  // Jig -> scanner rotation (p_scanner = rotation * p_jig + apex_mm), a proper rotation
  // (right-handed, orthonormal). Column j is the jig's axis j, i.e. minus the outward
  // normal of face j. kRefined: from the rigid-jig fit; kPaper: the rotation nearest to
  // the three group normals.
  //
  // Canonical face order: a scan cannot tell the faces of the (3-fold symmetric) jig
  // apart, so the faces are numbered such that the rotation is right-handed and column 0
  // (face 0) is the axis with the largest scanner-x component. The rotation is therefore
  // defined up to the jig's symmetry (a cyclic permutation of its axes).
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();

  // faces[j] is face j (jig plane x_j = 0), in the canonical order above.
  std::array<FaceFit, 3> faces;

  // Angles between the independently fitted face normals: {(0,1), (1,2), (0,2)}.
  std::array<double, 3> face_angles_deg = {90.0, 90.0, 90.0};

  // max |face_angles_deg[k] - 90|.
  double orthogonality_error_deg = 0.0;

  // Condition number (largest / smallest singular value) of the 3x3 matrix whose rows are
  // the three fitted face normals (the Eq. 2 system). 1 for exactly orthogonal faces.
  double condition_number = 1.0;

  // Provenance and effort.
  std::uint64_t seed = 0;
  ApexStrategy strategy = ApexStrategy::kRefined;
  std::size_t points_in = 0;    // points of the input cloud
  std::size_t points_used = 0;  // points in the final fit (face inliers, or sample points)
  int refine_iterations = 0;    // full-resolution refinement passes (0 for kPaper)

  // JigPose view of the result.
  JigPose Pose() const { return JigPose{apex_mm, rotation}; }
};

// Estimates the apex and orientation of the cube-corner jig in `cloud` (mm, scanner
// frame; the scanner at the origin, so face normals are oriented towards the origin).
//
// Errors:
//  * InvalidArgument: options fail Validate(), or the cloud has fewer than
//    min_cloud_points points or a non-finite coordinate.
//  * NotFound: "no cube-corner jig found: ..." (no three mutually perpendicular planes
//    near each other).
//  * FailedPrecondition: a quality gate failed: only two perpendicular faces visible,
//    several candidate corners (e.g. two jigs), too few points on a face, faces not
//    orthogonal within max_orthogonality_error_deg, or a face RMS above max_face_rms_mm.
// Every message carries the numbers that decided it.
absl::StatusOr<ApexResult> EstimateApex(const cloud::PointCloud& cloud, const ApexOptions& options);

}  // namespace calib::feature

#endif  // CALIB_FEATURE_APEX_H_
