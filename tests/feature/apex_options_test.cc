// Boundary tests of ApexOptions::Validate and CubeCornerJig::Validate: every limit, a
// value just inside is accepted and one just outside is InvalidArgument naming the field.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "calib/feature/apex.h"
#include "calib/feature/jig.h"

namespace calib::feature {
namespace {

using ::testing::HasSubstr;

double Above(double v) { return std::nextafter(v, std::numeric_limits<double>::infinity()); }
double Below(double v) { return std::nextafter(v, -std::numeric_limits<double>::infinity()); }

struct Limit {
  std::string field;
  std::function<void(ApexOptions&, double)> set;
  double inside;
  double outside;
};

// Around the defaults (leg 50, sample_radius 4, spread_max 4, initial_band 1.5), one
// field at a time.
std::vector<Limit> Limits() {
  auto d = [](double ApexOptions::*member) {
    return [member](ApexOptions& o, double v) { o.*member = v; };
  };
  auto i = [](int ApexOptions::*member) {
    return [member](ApexOptions& o, double v) { o.*member = static_cast<int>(v); };
  };
  auto z = [](std::size_t ApexOptions::*member) {
    return [member](ApexOptions& o, double v) { o.*member = static_cast<std::size_t>(v); };
  };
  const double leg = 50.0;
  return {
      // Lengths and ratios in (0, hi].
      {"sample_radius_mm", d(&ApexOptions::sample_radius_mm), leg, Above(leg)},
      {"normal_radius_mm", d(&ApexOptions::normal_radius_mm), 4.0, Above(4.0)},
      {"normal_radius_mm", d(&ApexOptions::normal_radius_mm), 1e-9, 0.0},
      {"spread_min_mm", d(&ApexOptions::spread_min_mm), 4.0, Above(4.0)},
      {"spread_min_mm", d(&ApexOptions::spread_min_mm), 1e-9, 0.0},
      {"spread_max_mm", d(&ApexOptions::spread_max_mm), 8.0, Above(8.0)},
      {"patch_max_flatness", d(&ApexOptions::patch_max_flatness), 1.0, Above(1.0)},
      {"patch_max_flatness", d(&ApexOptions::patch_max_flatness), 1e-9, 0.0},
      {"max_height_mm", d(&ApexOptions::max_height_mm), leg, Above(leg)},
      {"ambiguity_ratio", d(&ApexOptions::ambiguity_ratio), 1.0, Above(1.0)},
      {"ambiguity_ratio", d(&ApexOptions::ambiguity_ratio), 1e-9, 0.0},
      {"initial_band_mm", d(&ApexOptions::initial_band_mm), leg, Above(leg)},
      {"band_sigmas", d(&ApexOptions::band_sigmas), 100.0, Above(100.0)},
      {"band_sigmas", d(&ApexOptions::band_sigmas), 1e-9, 0.0},
      {"min_band_mm", d(&ApexOptions::min_band_mm), 1.5, Above(1.5)},
      {"min_band_mm", d(&ApexOptions::min_band_mm), 1e-9, 0.0},
      {"edge_margin_mm", d(&ApexOptions::edge_margin_mm), leg, Above(leg)},
      {"edge_margin_mm", d(&ApexOptions::edge_margin_mm), 1e-9, 0.0},
      {"convergence_mm", d(&ApexOptions::convergence_mm), 1.0, Above(1.0)},
      {"convergence_mm", d(&ApexOptions::convergence_mm), 1e-9, 0.0},
      {"max_orthogonality_error_deg", d(&ApexOptions::max_orthogonality_error_deg), 45.0,
       Above(45.0)},
      {"max_orthogonality_error_deg", d(&ApexOptions::max_orthogonality_error_deg), 1e-9, 0.0},
      {"max_face_rms_mm", d(&ApexOptions::max_face_rms_mm), leg, Above(leg)},
      {"max_face_rms_mm", d(&ApexOptions::max_face_rms_mm), 1e-9, 0.0},
      // Angles in (0, hi) degrees.
      {"normal_agreement_deg", d(&ApexOptions::normal_agreement_deg), Below(90.0), 90.0},
      {"normal_agreement_deg", d(&ApexOptions::normal_agreement_deg), 1e-9, 0.0},
      {"triangle_agreement_deg", d(&ApexOptions::triangle_agreement_deg), Below(90.0), 90.0},
      {"parallel_deg", d(&ApexOptions::parallel_deg), Below(45.0), 45.0},
      {"parallel_deg", d(&ApexOptions::parallel_deg), 1e-9, 0.0},
      {"in_plane_band_deg", d(&ApexOptions::in_plane_band_deg), Below(90.0), 90.0},
      {"perpendicular_deg", d(&ApexOptions::perpendicular_deg), Below(45.0), 45.0},
      {"perpendicular_deg", d(&ApexOptions::perpendicular_deg), 1e-9, 0.0},
      // Counts.
      {"sample_cloud_points", z(&ApexOptions::sample_cloud_points), 100, 99},
      {"num_samples", i(&ApexOptions::num_samples), 1, 0},
      {"num_samples", i(&ApexOptions::num_samples), 10'000'000, 10'000'001},
      {"num_patches", i(&ApexOptions::num_patches), 1, 0},
      {"num_patches", i(&ApexOptions::num_patches), 10'000'000, 10'000'001},
      {"min_neighbours", i(&ApexOptions::min_neighbours), 3, 2},
      {"min_neighbours", i(&ApexOptions::min_neighbours), 10000, 10001},
      {"min_group_support", i(&ApexOptions::min_group_support), 1, 0},
      {"max_refine_iterations", i(&ApexOptions::max_refine_iterations), 1, 0},
      {"max_refine_iterations", i(&ApexOptions::max_refine_iterations), 100, 101},
      {"coarse_refine_points", z(&ApexOptions::coarse_refine_points), 1000, 999},
      {"min_cloud_points", z(&ApexOptions::min_cloud_points), 10, 9},
      {"min_face_points", z(&ApexOptions::min_face_points), 3, 2},
  };
}

TEST(ApexOptionsLimitsTest, JustInsideIsValidJustOutsideNamesTheField) {
  for (const Limit& limit : Limits()) {
    ApexOptions inside;
    limit.set(inside, limit.inside);
    EXPECT_TRUE(inside.Validate().ok())
        << limit.field << " = " << limit.inside << ": " << inside.Validate();
    ApexOptions outside;
    limit.set(outside, limit.outside);
    const absl::Status s = outside.Validate();
    EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument)
        << limit.field << " = " << limit.outside;
    EXPECT_THAT(s.message(), HasSubstr("ApexOptions." + limit.field)) << limit.outside;
  }
}

TEST(ApexOptionsLimitsTest, UpperLimitsFollowTheLegLength) {
  ApexOptions o;
  o.jig.leg_length_mm = 30.0;
  o.max_face_rms_mm = 30.0;
  o.max_height_mm = 30.0;
  EXPECT_TRUE(o.Validate().ok()) << o.Validate();
  o.max_height_mm = Above(30.0);
  EXPECT_THAT(o.Validate().message(), HasSubstr("ApexOptions.max_height_mm"));
}

TEST(CubeCornerJigTest, LegLengthIsAnOpenInterval) {
  CubeCornerJig jig;
  for (const double inside : {Above(1.0), Below(1000.0), 50.0}) {
    jig.leg_length_mm = inside;
    EXPECT_TRUE(jig.Validate().ok()) << inside;
  }
  for (const double outside : {1.0, 1000.0, 0.0, std::nan("")}) {
    jig.leg_length_mm = outside;
    const absl::Status s = jig.Validate();
    EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument) << outside;
    EXPECT_THAT(s.message(), HasSubstr("leg_length_mm"));
  }
}

}  // namespace
}  // namespace calib::feature
