#include "server/verification.h"

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "calib/base/status_macros.h"
#include "calib/calibration/verify.h"
#include "server/convert.h"
#include "server/robot_registry.h"
#include "server/stored_job.h"
#include "server/validation.h"

namespace calib::server {
namespace {

namespace v1 = ::calib::v1;
namespace cal = ::calib::calibration;

void VerificationToProto(const cal::VerificationReport& r, const std::string& model_name,
                         v1::VerificationReport* out) {
  out->set_model_name(model_name);
  out->set_capture_count(r.observation_count);
  out->set_pose_count(r.pose_count);
  ErrorStatsToProto(r.distance_errors, out->mutable_distance_errors());
  ErrorStatsToProto(r.position_errors, out->mutable_position_errors());
  v1::RigidTransform* t = out->mutable_scanner_from_base();
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) t->add_rotation(r.scanner_from_base.linear()(i, j));
  }
  Vec3ToProto(r.scanner_from_base.translation(), t->mutable_translation_mm());
  for (const cal::RepeatedPose& p : r.repeated_poses) {
    v1::RepeatedPoseStats* g = out->add_repeated_poses();
    for (std::int32_t id : p.pose_ids) g->add_pose_ids(id);
    for (double q : p.joints_deg) g->add_joints_deg(q);
    Vec3ToProto(p.barycentre_mm, g->mutable_barycentre_mm());
    Vec3ToProto(p.commanded_mm, g->mutable_commanded_mm());
    g->set_mean_distance_mm(p.mean_distance_mm);
    g->set_std_distance_mm(p.std_distance_mm);
    g->set_rp_mm(p.rp_mm);
    g->set_ap_mm(p.ap_mm);
  }
  out->set_max_rp_mm(r.max_rp_mm);
  out->set_max_ap_mm(r.max_ap_mm);
  for (const cal::ThresholdCheck& c : r.checks) {
    v1::ThresholdCheck* o = out->add_checks();
    o->set_name(c.name);
    o->set_threshold_mm(c.threshold_mm);
    o->set_value_mm(c.value_mm);
    o->set_passed(c.passed);
  }
  out->set_passed(r.passed);
}

absl::StatusOr<cal::VerifyOptions> VerifyOptionsFrom(const v1::VerifyOptions& in) {
  cal::VerifyOptions o;
  o.max_distance_error_rms_mm = in.max_distance_error_rms_mm();
  o.max_distance_error_mm = in.max_distance_error_mm();
  o.max_rp_mm = in.max_rp_mm();
  o.max_ap_mm = in.max_ap_mm();
  if (in.same_pose_tolerance_deg() != 0) o.same_pose_tolerance_deg = in.same_pose_tolerance_deg();
  if (absl::Status s = o.Validate(); !s.ok()) {
    return absl::InvalidArgumentError(absl::StrCat("options.", s.message()));
  }
  return o;
}

struct VerifyModels {
  kinematics::RobotModel model;
  std::optional<kinematics::RobotModel> nominal;  // with job_id
};

absl::StatusOr<VerifyModels> VerifyModelsOf(storage::Store& store, const RobotRegistry& robots,
                                            const v1::VerifyRequest& req) {
  VerifyModels m;
  switch (req.model_case()) {
    case v1::VerifyRequest::kJobId: {
      RETURN_IF_ERROR(RequireNonEmpty(req.job_id(), "job_id"));
      ASSIGN_OR_RETURN(const storage::JobRecord job, store.GetJob(req.job_id()));
      if (job.state != storage::JobState::kSucceeded) {
        return absl::FailedPreconditionError(
            absl::StrCat("job '", job.job_id, "' is ", storage::JobStateName(job.state),
                         ": verification needs the calibrated model of a SUCCEEDED job",
                         storage::IsTerminal(job.state) ? "" : " (wait for it: WatchJob)"));
      }
      ASSIGN_OR_RETURN(const v1::CalibrationResult result, LoadResult(store, req.job_id()));
      ASSIGN_OR_RETURN(
          m.model, ParseModelText(result.calibrated_model_text(), "the job's calibrated model"));
      ASSIGN_OR_RETURN(m.nominal,
                       ParseModelText(result.nominal_model_text(), "the job's nominal model"));
      return m;
    }
    case v1::VerifyRequest::kModelText: {
      ASSIGN_OR_RETURN(m.model, ParseModelText(req.model_text(), "model_text"));
      return m;
    }
    case v1::VerifyRequest::kRobotModel: {
      RETURN_IF_ERROR(RequireNonEmpty(req.robot_model(), "robot_model"));
      ASSIGN_OR_RETURN(const RegisteredModel r, robots.Get(req.robot_model()));
      m.model = r.model;
      return m;
    }
    default:
      return absl::InvalidArgumentError(
          "no model: give job_id (a SUCCEEDED calibration job), model_text (a model file's "
          "text) or robot_model (a registered robot model)");
  }
}

}  // namespace

absl::StatusOr<v1::VerifyResponse> RunVerification(storage::Store& store,
                                                   const RobotRegistry& robots,
                                                   const v1::VerifyRequest& req) {
  ASSIGN_OR_RETURN(const storage::SessionRecord session, LoadSession(store, req.session_id()));
  ASSIGN_OR_RETURN(const cal::VerifyOptions options, VerifyOptionsFrom(req.options()));
  ASSIGN_OR_RETURN(const VerifyModels models, VerifyModelsOf(store, robots, req));
  RETURN_IF_ERROR(RequireAcceptedCaptures(session, kMinCapturesForVerification, "verification",
                                          " at distinct poses"));
  ASSIGN_OR_RETURN(const std::vector<storage::CaptureRecord> captures,
                   store.ListAcceptedCaptures(session.session_id));
  std::vector<cal::Observation> observations;
  observations.reserve(captures.size());
  for (const storage::CaptureRecord& c : captures) {
    cal::Observation& o = observations.emplace_back();
    o.pose_id = c.pose_id;
    o.joints_deg = c.joints_deg;
    o.apex_mm = Eigen::Vector3d(c.apex_mm[0], c.apex_mm[1], c.apex_mm[2]);
  }
  if (models.model.num_joints() != session.joint_count) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "the model '%s' has %d joints, the captures of session '%s' (robot '%s') have %d",
        models.model.name, models.model.num_joints(), session.session_id, session.robot_model,
        session.joint_count));
  }
  ASSIGN_OR_RETURN(const cal::VerificationReport report,
                   cal::Verify(models.model, observations, options));
  v1::VerifyResponse resp;
  resp.set_session_id(session.session_id);
  VerificationToProto(report, models.model.name, resp.mutable_report());
  resp.set_passed(report.passed);
  if (models.nominal.has_value()) {
    ASSIGN_OR_RETURN(const cal::VerificationReport nominal,
                     cal::Verify(*models.nominal, observations, options));
    VerificationToProto(nominal, models.nominal->name, resp.mutable_nominal());
  }
  return resp;
}

}  // namespace calib::server
