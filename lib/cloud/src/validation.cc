// Validation of a cloud against ValidationOptions: non-finite points dropped and counted,
// point-count and coordinate limits. See scan_io.h.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "calib/base/status_macros.h"
#include "calib/cloud/scan_io.h"
#include "point_buffer.h"

namespace calib::cloud {
namespace {

absl::Status TooManyPoints(std::size_t n, const ValidationOptions& options) {
  return absl::InvalidArgumentError(absl::StrCat("scan has ", n, " points, more than the ",
                                                 options.max_points, " allowed (max_points)"));
}

}  // namespace

absl::Status ValidationOptions::Validate() const {
  if (max_points == 0) {
    return absl::InvalidArgumentError("ValidationOptions.max_points must be at least 1");
  }
  if (min_points > max_points) {
    return absl::InvalidArgumentError(absl::StrCat("ValidationOptions.min_points (", min_points,
                                                   ") exceeds max_points (", max_points, ")"));
  }
  if (!(max_abs_coordinate_mm > 0) || std::isnan(max_abs_coordinate_mm)) {
    return absl::InvalidArgumentError(absl::StrCat(
        "ValidationOptions.max_abs_coordinate_mm must be > 0, got ", max_abs_coordinate_mm));
  }
  return absl::OkStatus();
}

absl::Status ValidateCloud(PointCloud& cloud, const ValidationOptions& options,
                           CloudReport* report) {
  RETURN_IF_ERROR(options.Validate());
  CloudReport r;
  if (report != nullptr) r.format = report->format;
  r.points_in = cloud.size();
  std::vector<Eigen::Vector3f>& pts = cloud.points;
  const float limit = static_cast<float>(
      std::min<double>(options.max_abs_coordinate_mm, std::numeric_limits<float>::max()));
  // One read-only pass (the common case writes nothing, so other threads may read the
  // points meanwhile); the non-finite points are dropped in a second pass only if any.
  std::size_t non_finite = 0;
  std::size_t bad_index = pts.size();  // the first point beyond the limit (input index)
  float bad_value = 0;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const float x = pts[i].x(), y = pts[i].y(), z = pts[i].z();
    if (!(std::isfinite(x) && std::isfinite(y) && std::isfinite(z))) {
      ++non_finite;
      continue;
    }
    const float m = std::max({std::abs(x), std::abs(y), std::abs(z)});
    if (m > limit && bad_index == pts.size()) {
      bad_index = i;
      bad_value = m;
    }
  }
  if (non_finite > 0) {
    std::erase_if(pts, [](const Eigen::Vector3f& p) { return !p.allFinite(); });
  }
  const std::size_t kept = pts.size();
  r.non_finite_dropped = r.points_in - kept;
  r.points_kept = kept;
  if (report != nullptr) *report = r;
  if (r.points_in == 0) return absl::InvalidArgumentError("scan is empty");
  if (kept < options.min_points) {
    return absl::InvalidArgumentError(
        absl::StrCat("scan has ", kept, " finite points (", r.non_finite_dropped,
                     " NaN/Inf dropped), at least ", options.min_points, " needed"));
  }
  if (kept > options.max_points) return TooManyPoints(kept, options);
  if (bad_index != r.points_in) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "point %d has |coordinate| %.3g mm > %g mm; the scan must be in millimetres, centred "
        "near the scanner (raise max_abs_coordinate_mm if this is intended)",
        bad_index, bad_value, options.max_abs_coordinate_mm));
  }
  return absl::OkStatus();
}

absl::StatusOr<PointCloud> CloudFromPackedXyz(const float* xyz, std::size_t count,
                                              const ValidationOptions& options,
                                              CloudReport* report) {
  RETURN_IF_ERROR(options.Validate());
  if (count > 0 && xyz == nullptr) {
    return absl::InvalidArgumentError(
        absl::StrCat("CloudFromPackedXyz: null buffer for ", count, " points"));
  }
  if (count > options.max_points) return TooManyPoints(count, options);
  PointCloud cloud;
  internal::ReservePoints(&cloud.points, count);
  cloud.points.resize(count);
  if (count > 0) std::memcpy(static_cast<void*>(cloud.points.data()), xyz, count * 12);
  RETURN_IF_ERROR(ValidateCloud(cloud, options, report));
  return cloud;
}

}  // namespace calib::cloud
