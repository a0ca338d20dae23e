// ApexOptions::Validate and the strategy names.
#include <string>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "calib/base/status_macros.h"
#include "calib/feature/apex.h"

namespace calib::feature {
namespace {

// InvalidArgument "ApexOptions.<name> must be <requirement>, got <value>" unless `ok`.
template <typename T>
absl::Status Require(bool ok, const char* name, const char* requirement, T value) {
  if (ok) return absl::OkStatus();
  return absl::InvalidArgumentError(
      absl::StrCat("ApexOptions.", name, " must be ", requirement, ", got ", value));
}

// A length or ratio in (0, hi].
absl::Status Positive(const char* name, double v, double hi) {
  if (!(v > 0.0 && v <= hi)) {
    return absl::InvalidArgumentError(
        absl::StrCat("ApexOptions.", name, " must be in (0, ", hi, "], got ", v));
  }
  return absl::OkStatus();
}

// An angle in (0, hi) degrees.
absl::Status Angle(const char* name, double v, double hi) {
  if (!(v > 0.0 && v < hi)) {
    return absl::InvalidArgumentError(
        absl::StrCat("ApexOptions.", name, " must be in (0, ", hi, ") degrees, got ", v));
  }
  return absl::OkStatus();
}

}  // namespace

std::string_view ApexStrategyName(ApexStrategy strategy) {
  switch (strategy) {
    case ApexStrategy::kRefined:
      return "refined";
    case ApexStrategy::kPaper:
      return "paper";
  }
  return "unknown";
}

absl::StatusOr<ApexStrategy> ParseApexStrategy(std::string_view name) {
  if (name == "refined") return ApexStrategy::kRefined;
  if (name == "paper") return ApexStrategy::kPaper;
  return absl::InvalidArgumentError(absl::StrCat("unknown apex strategy \"", std::string(name),
                                                 "\": use \"refined\" or \"paper\""));
}

absl::Status ApexOptions::Validate() const {
  RETURN_IF_ERROR(jig.Validate());
  if (strategy != ApexStrategy::kRefined && strategy != ApexStrategy::kPaper) {
    return absl::InvalidArgumentError("strategy must be kRefined or kPaper");
  }
  const double leg = jig.leg_length_mm;
  RETURN_IF_ERROR(Positive("sample_radius_mm", sample_radius_mm, leg));
  RETURN_IF_ERROR(Positive("normal_radius_mm", normal_radius_mm, sample_radius_mm));
  RETURN_IF_ERROR(Positive("spread_min_mm", spread_min_mm, spread_max_mm));
  RETURN_IF_ERROR(Positive("spread_max_mm", spread_max_mm, 2.0 * sample_radius_mm));
  RETURN_IF_ERROR(Angle("normal_agreement_deg", normal_agreement_deg, 90.0));
  RETURN_IF_ERROR(Angle("triangle_agreement_deg", triangle_agreement_deg, 90.0));
  RETURN_IF_ERROR(Positive("patch_max_flatness", patch_max_flatness, 1.0));
  RETURN_IF_ERROR(Angle("parallel_deg", parallel_deg, 45.0));
  RETURN_IF_ERROR(Angle("in_plane_band_deg", in_plane_band_deg, 90.0));
  RETURN_IF_ERROR(Positive("max_height_mm", max_height_mm, leg));
  RETURN_IF_ERROR(Angle("perpendicular_deg", perpendicular_deg, 45.0));
  RETURN_IF_ERROR(Positive("ambiguity_ratio", ambiguity_ratio, 1.0));
  RETURN_IF_ERROR(Positive("initial_band_mm", initial_band_mm, leg));
  RETURN_IF_ERROR(Positive("band_sigmas", band_sigmas, 100.0));
  RETURN_IF_ERROR(Positive("min_band_mm", min_band_mm, initial_band_mm));
  RETURN_IF_ERROR(Positive("edge_margin_mm", edge_margin_mm, leg));
  RETURN_IF_ERROR(Positive("convergence_mm", convergence_mm, 1.0));
  RETURN_IF_ERROR(Positive("max_orthogonality_error_deg", max_orthogonality_error_deg, 45.0));
  RETURN_IF_ERROR(Positive("max_face_rms_mm", max_face_rms_mm, leg));
  RETURN_IF_ERROR(Require(sample_cloud_points >= 100, "sample_cloud_points", "at least 100",
                          sample_cloud_points));
  RETURN_IF_ERROR(Require(num_samples >= 1 && num_samples <= 10'000'000, "num_samples",
                          "in [1, 1e7]", num_samples));
  RETURN_IF_ERROR(Require(num_patches >= 1 && num_patches <= 10'000'000, "num_patches",
                          "in [1, 1e7]", num_patches));
  RETURN_IF_ERROR(Require(min_neighbours >= 3 && min_neighbours <= 10000, "min_neighbours",
                          "in [3, 10000]", min_neighbours));
  RETURN_IF_ERROR(Require(min_group_support >= 1, "min_group_support", ">= 1", min_group_support));
  RETURN_IF_ERROR(Require(max_refine_iterations >= 1 && max_refine_iterations <= 100,
                          "max_refine_iterations", "in [1, 100]", max_refine_iterations));
  RETURN_IF_ERROR(Require(coarse_refine_points >= 1000, "coarse_refine_points", ">= 1000",
                          coarse_refine_points));
  RETURN_IF_ERROR(Require(min_cloud_points >= 10, "min_cloud_points", ">= 10", min_cloud_points));
  RETURN_IF_ERROR(Require(min_face_points >= 3, "min_face_points", ">= 3", min_face_points));
  return absl::OkStatus();
}

}  // namespace calib::feature
