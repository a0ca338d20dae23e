#include "feature_proto.h"

#include <cmath>
#include <cstdint>

namespace calibctl {

namespace v1 = calib::v1;

v1::Vec3 ToVec3(const Eigen::Vector3d& v) {
  v1::Vec3 out;
  out.set_x(v.x());
  out.set_y(v.y());
  out.set_z(v.z());
  return out;
}

v1::FeatureResult FeatureResultFromApex(const calib::feature::ApexResult& result,
                                        double estimate_ms) {
  v1::FeatureResult out;
  *out.mutable_apex_mm() = ToVec3(result.apex_mm);
  v1::Vec3* const axes[] = {out.mutable_axis_x(), out.mutable_axis_y(), out.mutable_axis_z()};
  for (int j = 0; j < 3; ++j) *axes[j] = ToVec3(result.rotation.col(j));
  double sum_sq_mm2 = 0;
  double face_points = 0;
  for (const calib::feature::FaceFit& face : result.faces) {
    *out.add_face_normals() = ToVec3(face.normal);
    v1::FaceQuality& quality = *out.add_faces();
    quality.set_point_count(static_cast<std::int32_t>(face.num_points));
    quality.set_rms_residual_mm(face.rms_residual_mm);
    const double n = static_cast<double>(face.num_points);
    sum_sq_mm2 += n * face.rms_residual_mm * face.rms_residual_mm;
    face_points += n;
  }
  out.set_rms_residual_mm(face_points > 0 ? std::sqrt(sum_sq_mm2 / face_points) : 0.0);
  out.set_orthogonality_error_deg(result.orthogonality_error_deg);
  out.set_condition_number(result.condition_number);
  out.set_points_used(static_cast<std::int64_t>(result.points_used));
  out.set_points_in(static_cast<std::int64_t>(result.points_in));
  out.set_estimate_ms(estimate_ms);
  return out;
}

}  // namespace calibctl
