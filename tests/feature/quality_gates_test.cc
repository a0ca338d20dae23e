// Boundary tests of the quality gates and limits of ApexOptions: for each, a value just
// inside is accepted and a value just outside fails with the documented code and reason.
// Where the deciding figure can be known independently (a face's point count, its noise
// RMS, the tilt of a face), the cloud is built point by point (synthetic_corner.h) and the
// figure is checked against the construction.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <regex>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "calib/feature/apex.h"
#include "calib/sim/scanner.h"
#include "synthetic_corner.h"
#include "test_scans.h"

namespace calib::feature {
namespace {

using ::calib::feature::test_util::AxisRotation;
using ::calib::feature::test_util::BaseScan;
using ::calib::feature::test_util::SyntheticCorner;
using ::calib::feature::test_util::SyntheticFace;
using Eigen::Vector3d;
using ::testing::HasSubstr;

JigPose TestPose() { return sim::FacingPose(Vector3d(10.0, -20.0, 700.0), 10.0, 30.0, 1); }

sim::RenderedScan Render(std::uint64_t seed, std::size_t points, bool cluttered) {
  absl::StatusOr<sim::RenderedScan> scan =
      sim::RenderScan(CubeCornerJig{}, {TestPose()}, BaseScan(seed, points, cluttered));
  EXPECT_TRUE(scan.ok()) << scan.status();
  return *std::move(scan);
}

std::size_t MinFacePoints(const ApexResult& r) {
  std::size_t m = r.faces[0].num_points;
  for (const FaceFit& f : r.faces) m = std::min(m, f.num_points);
  return m;
}

double MaxFaceRms(const ApexResult& r) {
  double m = 0.0;
  for (const FaceFit& f : r.faces) m = std::max(m, f.rms_residual_mm);
  return m;
}

// EstimateApex(cloud, options) is FailedPrecondition with `reason` in its message.
void ExpectFailedPrecondition(const cloud::PointCloud& cloud, const ApexOptions& options,
                              const std::string& reason) {
  const absl::Status s = EstimateApex(cloud, options).status();
  EXPECT_EQ(s.code(), absl::StatusCode::kFailedPrecondition) << s;
  EXPECT_THAT(s.message(), HasSubstr(reason));
}

// ---- min_cloud_points -------------------------------------------------------------------

TEST(QualityGatesTest, CloudWithExactlyMinCloudPointsIsAccepted) {
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<float> u(-50.0f, 50.0f);
  cloud::PointCloud cloud;
  const std::size_t min_points = ApexOptions{}.min_cloud_points;
  for (std::size_t i = 0; i < min_points; ++i) cloud.points.emplace_back(u(rng), u(rng), 700.0f);
  // Exactly the minimum: past the size check (no jig in it, so NotFound).
  EXPECT_EQ(EstimateApex(cloud, ApexOptions{}).status().code(), absl::StatusCode::kNotFound);
  cloud.points.pop_back();
  const absl::Status s = EstimateApex(cloud, ApexOptions{}).status();
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument) << s;
  EXPECT_THAT(s.message(), HasSubstr(absl::StrCat("has ", min_points - 1, " points, at least ",
                                                  min_points, " needed (min_cloud_points)")));
}

// ---- min_face_points --------------------------------------------------------------------

// Two full faces of 4000 points and a small patch of exactly 300 points on the third: the
// refined strategy's inliers are exactly the constructed points, so the gate decides at
// 300.
TEST(QualityGatesTest, FaceWithExactlyMinFacePointsIsAcceptedOneMoreIsNot) {
  std::array<SyntheticFace, 3> faces;
  faces[1].points = 300;
  faces[1].min_mm = 4.0;
  faces[1].max_mm = 14.0;
  const cloud::PointCloud cloud = SyntheticCorner(TestPose(), faces, 7);
  ApexOptions options;
  options.min_face_points = 300;
  const absl::StatusOr<ApexResult> r = EstimateApex(cloud, options);
  ASSERT_TRUE(r.ok()) << r.status();
  std::vector<std::size_t> counts;
  for (const FaceFit& f : r->faces) counts.push_back(f.num_points);
  std::sort(counts.begin(), counts.end());
  EXPECT_EQ(counts, (std::vector<std::size_t>{300, 4000, 4000}));

  options.min_face_points = 301;
  ExpectFailedPrecondition(cloud, options, "has 300 points, at least 301 needed (min_face_points)");
}

// kPaper counts 4 points per sample set; the gate decides at the smallest face's count.
TEST(QualityGatesTest, PaperFacePointsGateBoundary) {
  const sim::RenderedScan scan = Render(3, 20000, /*cluttered=*/false);
  ApexOptions options;
  options.strategy = ApexStrategy::kPaper;
  options.min_face_points = 3;
  const absl::StatusOr<ApexResult> loose = EstimateApex(scan.cloud, options);
  ASSERT_TRUE(loose.ok()) << loose.status();
  const std::size_t m = MinFacePoints(*loose);
  ASSERT_GE(m, 100u);
  for (const FaceFit& f : loose->faces) EXPECT_EQ(f.num_points % 4, 0u);
  options.min_face_points = m;
  const absl::StatusOr<ApexResult> at = EstimateApex(scan.cloud, options);
  ASSERT_TRUE(at.ok()) << at.status();
  EXPECT_EQ(at->apex_mm, loose->apex_mm);  // the gate changes nothing else
  options.min_face_points = m + 1;
  ExpectFailedPrecondition(
      scan.cloud, options,
      absl::StrCat("has ", m, " points, at least ", m + 1, " needed (min_face_points)"));
}

// ---- max_orthogonality_error_deg --------------------------------------------------------

// Face 2 of a built corner tilted by 2 deg about the jig's x axis: its angle to face 1
// becomes 88 or 92 deg, the others stay 90. The measured error decides the gate exactly.
TEST(QualityGatesTest, OrthogonalityGateBoundaryOnATiltedFace) {
  std::array<SyntheticFace, 3> faces;
  faces[2].tilt = AxisRotation(0, 2.0);
  const cloud::PointCloud cloud = SyntheticCorner(TestPose(), faces, 11);
  ApexOptions options;
  options.max_orthogonality_error_deg = 3.0;
  const absl::StatusOr<ApexResult> r = EstimateApex(cloud, options);
  ASSERT_TRUE(r.ok()) << r.status();
  const double e = r->orthogonality_error_deg;
  EXPECT_NEAR(e, 2.0, 0.05);
  int square = 0;
  for (const double a : r->face_angles_deg) square += std::abs(a - 90.0) < 0.05 ? 1 : 0;
  EXPECT_EQ(square, 2);

  options.max_orthogonality_error_deg = e;  // exactly at the limit: accepted
  ASSERT_TRUE(EstimateApex(cloud, options).ok());
  options.max_orthogonality_error_deg = std::nextafter(e, 0.0);
  ExpectFailedPrecondition(cloud, options, "faces not orthogonal within tolerance");
  // With the default 1 deg it fails as well.
  EXPECT_EQ(EstimateApex(cloud, ApexOptions{}).status().code(),
            absl::StatusCode::kFailedPrecondition);
}

// An independent construction of a non-orthogonal jig: a simulator scan (noise,
// outliers, flange) whose face-1 points are turned by 2 deg about the edge shared with
// face 0 (the jig's z axis, through the apex).
TEST(QualityGatesTest, WarpedSimulatorScanFailsTheOrthogonalityGate) {
  const JigPose pose = TestPose();
  sim::RenderedScan scan = Render(5, 30000, /*cluttered=*/true);
  const Eigen::Matrix3d warp = pose.rotation * AxisRotation(2, 2.0) * pose.rotation.transpose();
  for (std::size_t i = 0; i < scan.cloud.size(); ++i) {
    if (scan.labels[i] != sim::kLabelFace1) continue;
    const Vector3d p = scan.cloud.points[i].cast<double>() - pose.apex_mm;
    scan.cloud.points[i] = (warp * p + pose.apex_mm).cast<float>();
  }
  const absl::StatusOr<ApexResult> strict = EstimateApex(scan.cloud, ApexOptions{});
  EXPECT_EQ(strict.status().code(), absl::StatusCode::kFailedPrecondition) << strict.status();
  EXPECT_THAT(strict.status().message(), HasSubstr("faces not orthogonal within tolerance"));
  EXPECT_THAT(strict.status().message(), HasSubstr("max_orthogonality_error_deg 1.000"));

  ApexOptions relaxed;
  relaxed.max_orthogonality_error_deg = 2.5;
  const absl::StatusOr<ApexResult> r = EstimateApex(scan.cloud, relaxed);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_NEAR(r->orthogonality_error_deg, 2.0, 0.3);
}

// ---- max_face_rms_mm --------------------------------------------------------------------

// Uniform noise of +-0.03 mm across every face: each face's RMS is 0.03 / sqrt(3).
TEST(QualityGatesTest, FaceRmsMatchesConstructionAndDecidesTheGate) {
  std::array<SyntheticFace, 3> faces;
  for (SyntheticFace& f : faces) f.noise_mm = 0.03;
  const cloud::PointCloud cloud = SyntheticCorner(TestPose(), faces, 13);
  const absl::StatusOr<ApexResult> r = EstimateApex(cloud, ApexOptions{});
  ASSERT_TRUE(r.ok()) << r.status();
  for (const FaceFit& f : r->faces) EXPECT_NEAR(f.rms_residual_mm, 0.03 / std::sqrt(3.0), 0.0008);
  const double worst = MaxFaceRms(*r);

  ApexOptions options;
  options.max_face_rms_mm = worst;  // exactly at the limit: accepted
  ASSERT_TRUE(EstimateApex(cloud, options).ok());
  options.max_face_rms_mm = std::nextafter(worst, 0.0);
  ExpectFailedPrecondition(cloud, options, "residual too large");
}

TEST(QualityGatesTest, PaperFaceRmsGateBoundary) {
  const sim::RenderedScan scan = Render(4, 20000, /*cluttered=*/true);
  ApexOptions options;
  options.strategy = ApexStrategy::kPaper;
  const absl::StatusOr<ApexResult> r = EstimateApex(scan.cloud, options);
  ASSERT_TRUE(r.ok()) << r.status();
  const double worst = MaxFaceRms(*r);
  options.max_face_rms_mm = worst;
  ASSERT_TRUE(EstimateApex(scan.cloud, options).ok());
  options.max_face_rms_mm = std::nextafter(worst, 0.0);
  ExpectFailedPrecondition(scan.cloud, options, "residual too large");
}

// ---- perpendicular_deg (the face-angle test of the corner search) -----------------------

// Face 2 tilted by 3 deg: its group's normal is 87 deg from face 1's. The corner is found
// with perpendicular_deg just above 3 and not just below ("only two perpendicular faces",
// faces 0 and 1 still are).
TEST(QualityGatesTest, PerpendicularToleranceBoundary) {
  std::array<SyntheticFace, 3> faces;
  faces[2].tilt = AxisRotation(0, 3.0);
  const cloud::PointCloud cloud = SyntheticCorner(TestPose(), faces, 17);
  for (const ApexStrategy strategy : {ApexStrategy::kRefined, ApexStrategy::kPaper}) {
    ApexOptions options;
    options.strategy = strategy;
    options.max_orthogonality_error_deg = 5.0;
    options.perpendicular_deg = 3.2;
    const absl::StatusOr<ApexResult> r = EstimateApex(cloud, options);
    ASSERT_TRUE(r.ok()) << ApexStrategyName(strategy) << ": " << r.status();
    EXPECT_NEAR(r->orthogonality_error_deg, 3.0, 0.1) << ApexStrategyName(strategy);
    options.perpendicular_deg = 2.8;
    ExpectFailedPrecondition(cloud, options, "only two perpendicular faces");
  }
}

// ---- jig.leg_length_mm (the size test of the corner search) -----------------------------

// Every face's points in a 6 x 6 mm square centred 18 mm along both in-plane axes, so
// each face centroid lies 18 sqrt(2) = 25.46 mm from the apex. A corner is of jig size when
// that distance is at most leg + max(edge_margin_mm, 5 % of leg): with leg 25.2 (limit
// 26.46 mm) it is, with leg 23.5 (limit 24.68 mm) it is not. kPaper has no refit that would
// drop points outside the told leg's triangle, so only the corner test decides.
TEST(QualityGatesTest, CornerSizeFollowsTheLegLength) {
  std::array<SyntheticFace, 3> faces;
  for (SyntheticFace& f : faces) {
    f.points = 3000;
    f.min_mm = 15.0;
    f.max_mm = 21.0;
  }
  const cloud::PointCloud cloud = SyntheticCorner(TestPose(), faces, 19);
  ApexOptions options;
  options.strategy = ApexStrategy::kPaper;
  options.jig.leg_length_mm = 25.2;
  const absl::StatusOr<ApexResult> r = EstimateApex(cloud, options);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_LT((r->apex_mm - TestPose().apex_mm).norm(), 0.05);
  options.jig.leg_length_mm = 23.5;
  ExpectFailedPrecondition(cloud, options, "only two perpendicular faces");
}

// ---- ambiguity_ratio --------------------------------------------------------------------

// Two jigs: the message gives the two corners' supports s0 >= s1; the scan is ambiguous
// for ambiguity_ratio up to s1 / s0 and the strongest corner is taken just above it.
TEST(QualityGatesTest, AmbiguityRatioBoundary) {
  const JigPose a = sim::FacingPose(Vector3d(-70.0, 0.0, 700.0), 10.0, 20.0, 1);
  const JigPose b = sim::FacingPose(Vector3d(70.0, 10.0, 720.0), 10.0, 80.0, 2);
  sim::ScanOptions so;
  so.target_points = 30000;
  so.noise_sigma_mm = 0.02;
  so.seed = 6;
  so.holes = 4;
  absl::StatusOr<sim::RenderedScan> scan = sim::RenderScan(CubeCornerJig{}, {a, b}, so);
  ASSERT_TRUE(scan.ok()) << scan.status();
  ApexOptions options;
  options.strategy = ApexStrategy::kPaper;
  const absl::Status s = EstimateApex(scan->cloud, options).status();
  ASSERT_EQ(s.code(), absl::StatusCode::kFailedPrecondition) << s;
  std::smatch m;
  const std::string message(s.message());
  ASSERT_TRUE(
      std::regex_search(message, m, std::regex(R"(\((\d+) samples\) and .*\((\d+) samples\))")))
      << message;
  const double s0 = std::stod(m[1].str());
  const double s1 = std::stod(m[2].str());
  ASSERT_LT(s1, s0) << "the two corners need different supports for this test";
  const double ratio = s1 / s0;

  // The message's advice is right: raising the ratio above s1 / s0 accepts the strongest.
  EXPECT_THAT(message, HasSubstr("raise ambiguity_ratio"));
  options.ambiguity_ratio = ratio * (1.0 - 1e-9);
  EXPECT_THAT(EstimateApex(scan->cloud, options).status().message(),
              HasSubstr("several candidate corners"));
  options.ambiguity_ratio = ratio * (1.0 + 1e-9);
  const absl::StatusOr<ApexResult> r = EstimateApex(scan->cloud, options);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_LT(std::min((r->apex_mm - a.apex_mm).norm(), (r->apex_mm - b.apex_mm).norm()), 0.2);
}

// ---- sample_cloud_points, coarse_refine_points -----------------------------------------

// A cloud of exactly sample_cloud_points points is used whole (the same result as with a
// larger limit, bit for bit); one point fewer and the hypotheses come from a random
// subsample.
TEST(QualityGatesTest, SampleCloudPointsBoundary) {
  const sim::RenderedScan scan = Render(8, 8000, /*cluttered=*/true);
  const std::size_t n = scan.cloud.size();
  ApexOptions options;
  options.strategy = ApexStrategy::kPaper;
  options.sample_cloud_points = n + 1000;
  const absl::StatusOr<ApexResult> whole = EstimateApex(scan.cloud, options);
  ASSERT_TRUE(whole.ok()) << whole.status();
  options.sample_cloud_points = n;
  const absl::StatusOr<ApexResult> at = EstimateApex(scan.cloud, options);
  ASSERT_TRUE(at.ok()) << at.status();
  EXPECT_EQ(at->apex_mm, whole->apex_mm);
  EXPECT_EQ(at->points_used, whole->points_used);
  options.sample_cloud_points = n - 1;
  const absl::StatusOr<ApexResult> sub = EstimateApex(scan.cloud, options);
  ASSERT_TRUE(sub.ok()) << sub.status();
  EXPECT_NE(sub->apex_mm, whole->apex_mm);
}

// k = size / coarse_refine_points: a coarse stage (k >= 2, then at most 2 full-resolution
// passes) only from twice the limit; below, the same passes as without any limit.
TEST(QualityGatesTest, CoarseRefinePointsBoundary) {
  const sim::RenderedScan scan = Render(9, 20000, /*cluttered=*/true);
  const std::size_t n = scan.cloud.size();
  ASSERT_GE(n / 2, 1000u);
  ApexOptions options;
  options.coarse_refine_points = 100 * n;
  const absl::StatusOr<ApexResult> full = EstimateApex(scan.cloud, options);
  ASSERT_TRUE(full.ok()) << full.status();
  EXPECT_GE(full->refine_iterations, 3);
  options.coarse_refine_points = n / 2 + 1;  // k = 1
  const absl::StatusOr<ApexResult> k1 = EstimateApex(scan.cloud, options);
  ASSERT_TRUE(k1.ok()) << k1.status();
  EXPECT_EQ(k1->apex_mm, full->apex_mm);
  EXPECT_EQ(k1->refine_iterations, full->refine_iterations);
  options.coarse_refine_points = n / 2;  // k = 2
  const absl::StatusOr<ApexResult> k2 = EstimateApex(scan.cloud, options);
  ASSERT_TRUE(k2.ok()) << k2.status();
  EXPECT_LE(k2->refine_iterations, 2);
  EXPECT_LT((k2->apex_mm - full->apex_mm).norm(), 1e-4);
}

}  // namespace
}  // namespace calib::feature
