#include "quality_gates.h"

#include <cstddef>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"

namespace calib::feature::internal {

absl::Status CheckQualityGates(const ApexResult& r, const ApexOptions& o) {
  for (int j = 0; j < 3; ++j) {
    const FaceFit& f = r.faces[static_cast<std::size_t>(j)];
    if (f.num_points < o.min_face_points) {
      return absl::FailedPreconditionError(absl::StrCat(
          "face ", j, " of the jig has ", f.num_points, " points, at least ", o.min_face_points,
          " needed (min_face_points): scan the jig so that all three faces are well visible"));
    }
  }
  if (r.orthogonality_error_deg > o.max_orthogonality_error_deg) {
    return absl::FailedPreconditionError(absl::StrFormat(
        "faces not orthogonal within tolerance: face angles %.3f, %.3f, %.3f deg, error "
        "%.3f deg > max_orthogonality_error_deg %.3f; check the jig or the scan",
        r.face_angles_deg[0], r.face_angles_deg[1], r.face_angles_deg[2], r.orthogonality_error_deg,
        o.max_orthogonality_error_deg));
  }
  for (int j = 0; j < 3; ++j) {
    const FaceFit& f = r.faces[static_cast<std::size_t>(j)];
    if (f.rms_residual_mm > o.max_face_rms_mm) {
      return absl::FailedPreconditionError(absl::StrFormat(
          "residual too large: face %d RMS %.4f mm > max_face_rms_mm %.4f mm (%d points); "
          "the face is not flat in the scan (noise, reflections?)",
          j, f.rms_residual_mm, o.max_face_rms_mm, static_cast<int>(f.num_points)));
    }
  }
  return absl::OkStatus();
}

}  // namespace calib::feature::internal
