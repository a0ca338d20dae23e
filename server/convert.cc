#include "server/convert.h"

#include <cmath>
#include <cstddef>
#include <string>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "calib/base/status_macros.h"
#include "calib/base/text.h"
#include "calib/kinematics/model_file.h"
#include "server/string_limits.h"

namespace calib::server {
namespace {

// One table per enum: the API's value and the library's, in both directions. The
// UNSPECIFIED (0) value of the API is not in the tables: it keeps the library's default.
template <typename Proto, typename Lib>
struct EnumPair {
  Proto proto;
  Lib lib;
};

constexpr EnumPair<calib::v1::Method, calibration::Method> kMethods[] = {
    {calib::v1::METHOD_LEVENBERG_MARQUARDT, calibration::Method::kLevenbergMarquardt},
    {calib::v1::METHOD_PAPER, calibration::Method::kPaper}};
constexpr EnumPair<calib::v1::PairMode, calibration::PairMode> kPairModes[] = {
    {calib::v1::PAIR_MODE_ALL_PAIRS, calibration::PairMode::kAllPairs},
    {calib::v1::PAIR_MODE_REFERENCE_POSE, calibration::PairMode::kReferencePose}};
constexpr EnumPair<calib::v1::MeasurementModel, calibration::MeasurementModel>
    kMeasurementModels[] = {
        {calib::v1::MEASUREMENT_MODEL_DISTANCE, calibration::MeasurementModel::kDistance},
        {calib::v1::MEASUREMENT_MODEL_POSITION, calibration::MeasurementModel::kPosition},
        {calib::v1::MEASUREMENT_MODEL_POSE, calibration::MeasurementModel::kPose}};
constexpr EnumPair<calib::v1::Loss, calibration::Loss> kLosses[] = {
    {calib::v1::LOSS_NONE, calibration::Loss::kNone},
    {calib::v1::LOSS_HUBER, calibration::Loss::kHuber},
    {calib::v1::LOSS_CAUCHY, calibration::Loss::kCauchy}};

// The library's value of the request's `field` (enum `type_name`): unchanged for 0
// (unspecified), InvalidArgument for a value outside the table.
template <typename Proto, typename Lib, size_t N>
absl::Status EnumFromProto(Proto value, const EnumPair<Proto, Lib> (&table)[N],
                           absl::string_view field, absl::string_view type_name, Lib* out) {
  if (static_cast<int>(value) == 0) return absl::OkStatus();
  for (const EnumPair<Proto, Lib>& e : table) {
    if (e.proto == value) {
      *out = e.lib;
      return absl::OkStatus();
    }
  }
  return absl::InvalidArgumentError(
      absl::StrCat(field, " ", static_cast<int>(value), " is not a known ", type_name));
}

template <typename Proto, typename Lib, size_t N>
Proto EnumToProto(Lib value, const EnumPair<Proto, Lib> (&table)[N]) {
  for (const EnumPair<Proto, Lib>& e : table) {
    if (e.lib == value) return e.proto;
  }
  return table[0].proto;
}

}  // namespace

void Vec3ToProto(const Eigen::Vector3d& v, calib::v1::Vec3* out) {
  out->set_x(v.x());
  out->set_y(v.y());
  out->set_z(v.z());
}

Eigen::Vector3d Vec3FromProto(const calib::v1::Vec3& v) {
  return Eigen::Vector3d(v.x(), v.y(), v.z());
}

void ErrorStatsToProto(const calibration::ErrorStats& s, calib::v1::ErrorStats* out) {
  out->set_count(s.count);
  out->set_max_abs_mm(s.max_abs_mm);
  out->set_mean_abs_mm(s.mean_abs_mm);
  out->set_rms_mm(s.rms_mm);
}

void ToErrorStatus(const absl::Status& status, calib::v1::ErrorStatus* out) {
  out->set_code(static_cast<int>(status.code()));
  out->set_message(std::string(status.message()));
}

void SetTimestamp(int64_t unix_ms, google::protobuf::Timestamp* out) {
  out->set_seconds(unix_ms / 1000);
  out->set_nanos(static_cast<int>((unix_ms % 1000) * 1'000'000));
}

void SessionToProto(const storage::SessionRecord& r, calib::v1::Session* out) {
  out->set_session_id(r.session_id);
  out->set_display_name(r.display_name);
  out->set_robot_model(r.robot_model);
  out->mutable_jig()->set_leg_length_mm(r.jig_leg_length_mm);
  SetTimestamp(r.create_time_ms, out->mutable_create_time());
  out->set_capture_count(r.capture_count);
  out->set_accepted_capture_count(r.accepted_capture_count);
  out->set_joint_count(r.joint_count);
}

void CaptureToProto(const storage::CaptureRecord& r, calib::v1::Capture* out) {
  out->set_session_id(r.session_id);
  out->set_pose_id(r.pose_id);
  for (double j : r.joints_deg) out->add_joints_deg(j);
  out->set_source(static_cast<calib::v1::CaptureSource>(static_cast<int>(r.source)));
  out->set_state(static_cast<calib::v1::CaptureState>(static_cast<int>(r.state)));
  out->set_rejection_reason(base::CutUtf8(r.rejection_reason, kReasonMaxBytes));
  out->mutable_apex_mm()->set_x(r.apex_mm[0]);
  out->mutable_apex_mm()->set_y(r.apex_mm[1]);
  out->mutable_apex_mm()->set_z(r.apex_mm[2]);
  if (!r.feature_data.empty()) {
    // Stored by this server; a parse failure would leave the field empty, never crash.
    (void)out->mutable_feature()->ParseFromString(r.feature_data);
  }
  out->set_point_count(r.point_count);
  SetTimestamp(r.create_time_ms, out->mutable_create_time());
  for (const storage::MarkerPointRecord& m : r.markers) {
    calib::v1::MarkerPoint* mp = out->add_markers();
    mp->set_marker(m.marker);
    Vec3ToProto(Eigen::Vector3d(m.position_mm[0], m.position_mm[1], m.position_mm[2]),
                mp->mutable_position_mm());
  }
}

void FeatureToProto(const feature::ApexResult& r, double estimate_ms,
                    calib::v1::FeatureResult* out) {
  Vec3ToProto(r.apex_mm, out->mutable_apex_mm());
  Vec3ToProto(r.rotation.col(0), out->mutable_axis_x());
  Vec3ToProto(r.rotation.col(1), out->mutable_axis_y());
  Vec3ToProto(r.rotation.col(2), out->mutable_axis_z());
  double sum_sq = 0;
  double n = 0;
  for (const feature::FaceFit& f : r.faces) {
    Vec3ToProto(f.normal, out->add_face_normals());
    calib::v1::FaceQuality* q = out->add_faces();
    q->set_point_count(static_cast<int>(f.num_points));
    q->set_rms_residual_mm(f.rms_residual_mm);
    sum_sq += f.rms_residual_mm * f.rms_residual_mm * static_cast<double>(f.num_points);
    n += static_cast<double>(f.num_points);
  }
  out->set_orthogonality_error_deg(r.orthogonality_error_deg);
  out->set_condition_number(r.condition_number);
  out->set_rms_residual_mm(n > 0 ? std::sqrt(sum_sq / n) : 0.0);
  out->set_points_used(static_cast<int64_t>(r.points_used));
  out->set_points_in(static_cast<int64_t>(r.points_in));
  out->set_estimate_ms(estimate_ms);
}

void ModelToProto(const kinematics::RobotModel& m, bool builtin, const std::string& description,
                  calib::v1::RobotModel* out) {
  out->set_name(m.name);
  out->set_builtin(builtin);
  out->set_joint_count(m.num_joints());
  for (const kinematics::Link& l : m.links) {
    calib::v1::LinkParameters* p = out->add_links();
    p->set_a_mm(l.a_mm);
    p->set_alpha_deg(l.alpha_deg);
    p->set_d_mm(l.d_mm);
    p->set_theta_offset_deg(l.theta_offset_deg);
    p->set_beta_deg(l.beta_deg);
    if (l.prismatic()) {
      p->set_joint_type(calib::v1::JOINT_TYPE_PRISMATIC);
      p->set_joint_min_mm(l.joint_min_mm);
      p->set_joint_max_mm(l.joint_max_mm);
    } else {
      p->set_joint_type(calib::v1::JOINT_TYPE_REVOLUTE);
      p->set_joint_min_deg(l.joint_min_deg);
      p->set_joint_max_deg(l.joint_max_deg);
    }
  }
  Vec3ToProto(m.tool_mm, out->mutable_tool_offset_mm());
  if (m.has_base()) {
    Vec3ToProto(m.base_xyz_mm, out->mutable_base_xyz_mm());
    Vec3ToProto(m.base_rpy_deg, out->mutable_base_rpy_deg());
  }
  out->set_model_text(kinematics::ModelToYaml(m));
  out->set_description(description);
}

absl::StatusOr<calibration::CalibrationOptions> OptionsFromProto(
    const calib::v1::SubmitCalibrationRequest& req) {
  calibration::CalibrationOptions o;
  const calib::v1::CalibrationOptions& p = req.options();
  RETURN_IF_ERROR(EnumFromProto(p.method(), kMethods, "options.method", "Method", &o.method));
  // The paper's method pairs every pose with the reference pose unless pairs says otherwise.
  if (o.method == calibration::Method::kPaper) o.pairs = calibration::PairMode::kReferencePose;
  RETURN_IF_ERROR(EnumFromProto(p.pairs(), kPairModes, "options.pairs", "PairMode", &o.pairs));
  RETURN_IF_ERROR(
      EnumFromProto(p.model(), kMeasurementModels, "options.model", "MeasurementModel", &o.model));
  RETURN_IF_ERROR(EnumFromProto(p.loss(), kLosses, "options.loss", "Loss", &o.loss));
  if (p.loss_scale_mm() != 0) o.loss_scale_mm = p.loss_scale_mm();
  if (p.max_iterations() != 0) o.max_iterations = p.max_iterations();
  if (p.function_tolerance() != 0) o.function_tolerance = p.function_tolerance();
  if (p.parameter_tolerance() != 0) o.parameter_tolerance = p.parameter_tolerance();
  if (p.gradient_tolerance() != 0) o.gradient_tolerance = p.gradient_tolerance();
  o.k_folds = p.k_folds();
  o.pinned_parameters.assign(p.pinned_parameters().begin(), p.pinned_parameters().end());
  o.freed_parameters.assign(p.freed_parameters().begin(), p.freed_parameters().end());
  if (p.identifiability_threshold() != 0) {
    o.identifiability_threshold = p.identifiability_threshold();
  }
  if (p.has_min_pose_separation_deg()) o.min_pose_separation_deg = p.min_pose_separation_deg();
  if (p.orientation_weight_mm_per_deg() != 0) {
    o.orientation_weight_mm_per_deg = p.orientation_weight_mm_per_deg();
  }
  if (p.has_check_joint_limits()) o.check_joint_limits = p.check_joint_limits();
  for (const calib::v1::Vec3& t : p.marker_offsets_mm()) {
    o.marker_offsets_mm.push_back({t.x(), t.y(), t.z()});
  }

  const calib::v1::Split& s = req.split();
  if (s.has_test_fraction()) o.split.test_fraction = s.test_fraction();
  if (s.has_seed()) o.split.seed = s.seed();
  o.split.train_pose_ids.assign(s.train_pose_ids().begin(), s.train_pose_ids().end());
  o.split.test_pose_ids.assign(s.test_pose_ids().begin(), s.test_pose_ids().end());
  if (s.has_reference_pose_id()) o.split.reference_pose_id = s.reference_pose_id();
  RETURN_IF_ERROR(o.Validate());
  return o;
}

void ResultToProto(const calibration::CalibrationResult& r, calib::v1::CalibrationResult* out) {
  out->set_robot_name(r.robot_name);
  out->set_method(EnumToProto(r.method, kMethods));
  out->set_pairs(EnumToProto(r.pairs, kPairModes));
  out->set_model(EnumToProto(r.model, kMeasurementModels));
  out->set_nominal_model_text(kinematics::ModelToYaml(r.nominal_model));
  out->set_calibrated_model_text(kinematics::ModelToYaml(r.calibrated_model));
  for (const calibration::ParameterReport& p : r.parameters) {
    calib::v1::ParameterReport* q = out->add_parameters();
    q->set_name(p.name);
    q->set_unit(p.unit);
    q->set_nominal(p.nominal);
    q->set_value(p.value);
    q->set_delta(p.delta);
    q->set_std_error(p.std_error);
    q->set_identified(p.identified);
    q->set_pinned(p.pinned);
    q->set_freed(p.freed);
    q->set_fixed_reason(p.fixed_reason);
  }
  const calibration::ParameterCorrelation& pc = r.parameter_correlation;
  if (!pc.names.empty()) {
    calib::v1::ParameterCorrelation* c = out->mutable_parameter_correlation();
    c->mutable_parameters()->Assign(pc.names.begin(), pc.names.end());
    for (Eigen::Index i = 0; i < pc.rho.rows(); ++i) {
      for (Eigen::Index k = 0; k < pc.rho.cols(); ++k) c->add_rho(pc.rho(i, k));
    }
  }
  ErrorStatsToProto(r.stats.train_before, out->mutable_stats()->mutable_train_before());
  ErrorStatsToProto(r.stats.train_after, out->mutable_stats()->mutable_train_after());
  ErrorStatsToProto(r.stats.test_before, out->mutable_stats()->mutable_test_before());
  ErrorStatsToProto(r.stats.test_after, out->mutable_stats()->mutable_test_after());
  for (const calibration::IterationRecord& it : r.history) {
    calib::v1::IterationRecord* q = out->add_history();
    q->set_iteration(it.iteration);
    q->set_rms_mm(it.rms_mm);
    q->set_test_rms_mm(it.test_rms_mm);
    q->set_step_norm(it.step_norm);
    q->set_lambda(it.lambda);
    q->set_accepted(it.accepted);
  }
  const calibration::Diagnostics& d = r.diagnostics;
  calib::v1::Diagnostics* dq = out->mutable_diagnostics();
  dq->set_num_poses(d.num_poses);
  dq->set_num_train_poses(d.num_train_poses);
  dq->set_num_test_poses(d.num_test_poses);
  dq->set_num_residuals(d.num_residuals);
  dq->set_num_parameters(d.num_parameters);
  dq->set_num_identified(d.num_identified);
  dq->set_rank(d.rank);
  dq->set_condition_number(d.condition_number);
  dq->set_observability_index(d.observability_index);
  dq->set_noise_sigma_mm(d.noise_sigma_mm);
  dq->set_reference_pose_id(d.reference_pose_id);
  for (std::int32_t id : d.train_pose_ids) dq->add_train_pose_ids(id);
  for (std::int32_t id : d.test_pose_ids) dq->add_test_pose_ids(id);
  if (d.scanner_from_base.has_value()) {
    calib::v1::RigidTransform* t = dq->mutable_scanner_from_base();
    const Eigen::Matrix3d rot = d.scanner_from_base->rotation();
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) t->add_rotation(rot(i, j));
    }
    Vec3ToProto(d.scanner_from_base->translation(), t->mutable_translation_mm());
  }
  if (d.flange_to_jig.has_value()) {
    calib::v1::RigidTransform* t = dq->mutable_flange_to_jig();
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) t->add_rotation((*d.flange_to_jig)(i, j));
    }
    Vec3ToProto(r.calibrated_model.tool_mm, t->mutable_translation_mm());
  }
  out->set_converged(r.converged);
  out->set_termination_reason(r.termination_reason);
  out->set_iterations(r.iterations);
  if (r.kfold.has_value()) {
    calib::v1::KFoldStats* k = out->mutable_kfold();
    k->set_k(r.kfold->k);
    for (const calibration::FoldResult& f : r.kfold->folds) {
      calib::v1::FoldResult* fq = k->add_folds();
      for (std::int32_t id : f.test_pose_ids) fq->add_test_pose_ids(id);
      ErrorStatsToProto(f.test_before, fq->mutable_test_before());
      ErrorStatsToProto(f.test_after, fq->mutable_test_after());
      fq->set_converged(f.converged);
    }
    k->set_mean_test_rms_before_mm(r.kfold->mean_test_rms_before_mm);
    k->set_mean_test_rms_after_mm(r.kfold->mean_test_rms_after_mm);
    k->set_std_test_rms_after_mm(r.kfold->std_test_rms_after_mm);
  }
}

void JobToProto(const storage::JobRecord& r, const calib::v1::CalibrationResult* result,
                calib::v1::Job* out) {
  out->set_name(absl::StrCat("jobs/", r.job_id));
  out->set_job_id(r.job_id);
  out->set_session_id(r.session_id);
  out->set_display_name(r.display_name);
  out->set_state(static_cast<calib::v1::JobState>(static_cast<int>(r.state)));
  out->set_done(storage::IsTerminal(r.state));
  if (r.state == storage::JobState::kFailed || r.state == storage::JobState::kCancelled) {
    out->mutable_error()->set_code(r.error_code);
    // Bounded, so that a page of ListJobs has a known worst case (string_limits.h).
    out->mutable_error()->set_message(base::CutUtf8(r.error_message, kTextMaxBytes));
  }
  if (result != nullptr) *out->mutable_result() = *result;
  calib::v1::JobProgress* p = out->mutable_progress();
  p->set_state(out->state());
  p->set_iteration(r.iteration);
  p->set_max_iterations(r.max_iterations);
  p->set_rms_mm(r.rms_mm);
  p->set_stage(r.stage);
  if (!r.request_data.empty()) (void)out->mutable_request()->ParseFromString(r.request_data);
  SetTimestamp(r.create_time_ms, out->mutable_create_time());
  if (r.start_time_ms != 0) SetTimestamp(r.start_time_ms, out->mutable_start_time());
  if (r.end_time_ms != 0) SetTimestamp(r.end_time_ms, out->mutable_end_time());
  out->set_attempt(r.attempt);
  out->set_capture_count(r.capture_count);
}

}  // namespace calib::server
