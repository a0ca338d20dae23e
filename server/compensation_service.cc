// calib.v1.CompensationService: corrected joints for targets, from a finished job's models
// or an inline calibrated model (calib::compensation; docs/compensation.md).
#include <memory>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "calib/base/grpc_status.h"
#include "calib/base/status_macros.h"
#include "calib/base/text.h"
#include "calib/compensation/compensate.h"
#include "calib/compensation/euler_angles.h"
#include "calib/v1/compensation.grpc.pb.h"
#include "server/convert.h"
#include "server/handler.h"
#include "server/robot_registry.h"
#include "server/services.h"
#include "server/stored_job.h"
#include "server/validation.h"

namespace calib::server {
namespace {

namespace v1 = ::calib::v1;
namespace comp = ::calib::compensation;

struct Models {
  kinematics::RobotModel nominal;
  kinematics::RobotModel calibrated;
};

// The request's options over the library's defaults (0 = default).
absl::StatusOr<comp::CompensationOptions> OptionsFrom(const v1::CompensationOptions& in) {
  comp::CompensationOptions o;
  if (in.max_iterations() != 0) o.max_iterations = in.max_iterations();
  if (in.tolerance_mm() != 0) o.tolerance_mm = in.tolerance_mm();
  if (in.tolerance_deg() != 0) o.tolerance_deg = in.tolerance_deg();
  if (in.damping() != 0) o.damping = in.damping();
  if (in.max_step_deg() != 0) o.max_step_deg = in.max_step_deg();
  if (in.residual_limit_mm() != 0) o.residual_limit_mm = in.residual_limit_mm();
  if (in.residual_limit_deg() != 0) o.residual_limit_deg = in.residual_limit_deg();
  if (in.max_correction_deg() != 0) o.max_correction_deg = in.max_correction_deg();
  switch (in.alignment()) {
    case v1::CompensationOptions::FRAME_ALIGNMENT_UNSPECIFIED:
    case v1::CompensationOptions::FRAME_ALIGNMENT_RIGID_FIT:
      o.alignment = comp::FrameAlignment::kRigidFit;
      break;
    case v1::CompensationOptions::FRAME_ALIGNMENT_NONE:
      o.alignment = comp::FrameAlignment::kNone;
      break;
    default:
      return absl::InvalidArgumentError(
          absl::StrCat("options.alignment = ", static_cast<int>(in.alignment()),
                       " is unknown: use FRAME_ALIGNMENT_RIGID_FIT or FRAME_ALIGNMENT_NONE"));
  }
  RETURN_IF_ERROR(o.Validate());
  return o;
}

std::vector<comp::Target> TargetsFrom(const v1::CompensateRequest& req) {
  std::vector<comp::Target> targets;
  targets.reserve(static_cast<size_t>(req.targets_size()));
  for (const v1::CompensationTarget& t : req.targets()) {
    comp::Target& c = targets.emplace_back();
    c.joints_deg.assign(t.joints_deg().begin(), t.joints_deg().end());
    if (t.has_position_mm()) c.position_mm = Vec3FromProto(t.position_mm());
    if (t.has_rotation_deg()) c.rotation_deg = Vec3FromProto(t.rotation_deg());
  }
  return targets;
}

void ResultToProto(const comp::CompensationResult& r, const Models& models,
                   v1::CompensateResponse* resp) {
  resp->set_nominal_model_name(models.nominal.name);
  resp->set_calibrated_model_name(models.calibrated.name);
  Vec3ToProto(r.frame.nominal_from_calibrated.translation(), resp->mutable_frame_translation_mm());
  Vec3ToProto(comp::ToEulerXyzDeg(r.frame.nominal_from_calibrated.linear()),
              resp->mutable_frame_rotation_deg());
  resp->set_frame_fit_rms_mm(r.frame.rms_mm);
  resp->set_frame_fit_max_mm(r.frame.max_mm);
  for (size_t i = 0; i < r.targets.size(); ++i) {
    const comp::TargetResult& t = r.targets[i];
    v1::TargetCompensation* out = resp->add_results();
    out->set_target(static_cast<int>(i) + 1);
    for (double q : t.nominal_joints_deg) out->add_nominal_joints_deg(q);
    for (double q : t.corrected_joints_deg) out->add_corrected_joints_deg(q);
    out->set_residual_mm(t.residual_mm);
    out->set_residual_deg(t.residual_deg);
    out->set_reachable(t.reachable);
    out->set_reason(t.reason);
    out->set_iterations(t.iterations);
    Vec3ToProto(t.filtered_position_mm, out->mutable_filtered_position_mm());
    Vec3ToProto(t.filtered_rotation_deg, out->mutable_filtered_rotation_deg());
  }
}

class CompensationService final : public v1::CompensationService::Service {
 public:
  explicit CompensationService(ServiceContext* ctx) : ctx_(ctx) {}

  grpc::Status Compensate(grpc::ServerContext* context, const v1::CompensateRequest* req,
                          v1::CompensateResponse* resp) override {
    // A job's models are the job's session's: its caller must see that session.
    const Access access = req->model_case() == v1::CompensateRequest::kJobId
                              ? Access::Job(req->job_id())
                              : Access::Any();
    return Serve(*ctx_, context, *req, access, [&] { return Run(*req, resp); });
  }

 private:
  absl::Status Run(const v1::CompensateRequest& req, v1::CompensateResponse* resp) {
    ASSIGN_OR_RETURN(const Models models, ModelsOf(req));
    if (req.targets_size() == 0) {
      return absl::InvalidArgumentError(
          "targets is empty: give at least one target (nominal joints, or a position with a "
          "seed joint set)");
    }
    ASSIGN_OR_RETURN(const comp::CompensationOptions options, OptionsFrom(req.options()));
    const std::vector<comp::Target> targets = TargetsFrom(req);
    ASSIGN_OR_RETURN(const comp::CompensationResult result,
                     comp::Compensate(models.nominal, models.calibrated, targets, options));
    ResultToProto(result, models, resp);
    return absl::OkStatus();
  }

  absl::StatusOr<Models> ModelsOf(const v1::CompensateRequest& req) {
    Models m;
    switch (req.model_case()) {
      case v1::CompensateRequest::kJobId: {
        RETURN_IF_ERROR(RequireNonEmpty(req.job_id(), "job_id"));
        if (!req.nominal_robot_model().empty() || !req.nominal_model_text().empty()) {
          return absl::InvalidArgumentError(
              "nominal_robot_model / nominal_model_text are for model_text: with job_id the "
              "nominal model is the job's");
        }
        ASSIGN_OR_RETURN(const storage::JobRecord job, ctx_->store->GetJob(req.job_id()));
        if (job.state != storage::JobState::kSucceeded) {
          return absl::FailedPreconditionError(
              absl::StrCat("job '", job.job_id, "' is ", storage::JobStateName(job.state),
                           ": compensation needs the calibrated model of a SUCCEEDED job",
                           storage::IsTerminal(job.state) ? "" : " (wait for it: WatchJob)"));
        }
        ASSIGN_OR_RETURN(const v1::CalibrationResult result,
                         LoadResult(*ctx_->store, req.job_id()));
        ASSIGN_OR_RETURN(m.nominal,
                         ParseModelText(result.nominal_model_text(), "the job's nominal model"));
        ASSIGN_OR_RETURN(m.calibrated, ParseModelText(result.calibrated_model_text(),
                                                      "the job's calibrated model"));
        return m;
      }
      case v1::CompensateRequest::kModelText: {
        ASSIGN_OR_RETURN(m.calibrated, ParseModelText(req.model_text(), "model_text"));
        if (!req.nominal_robot_model().empty() && !req.nominal_model_text().empty()) {
          return absl::InvalidArgumentError(
              "give nominal_robot_model or nominal_model_text, not both");
        }
        if (!req.nominal_model_text().empty()) {
          ASSIGN_OR_RETURN(m.nominal,
                           ParseModelText(req.nominal_model_text(), "nominal_model_text"));
          return m;
        }
        const std::string name =
            req.nominal_robot_model().empty() ? m.calibrated.name : req.nominal_robot_model();
        absl::StatusOr<RegisteredModel> nominal = ctx_->robots->Get(name);
        if (!nominal.ok()) {
          return absl::Status(
              nominal.status().code(),
              absl::StrCat("nominal model: ", nominal.status().message(),
                           req.nominal_robot_model().empty()
                               ? " (the name in model_text; set nominal_robot_model or "
                                 "nominal_model_text to choose the nominal model)"
                               : ""));
        }
        m.nominal = nominal->model;
        return m;
      }
      default:
        return absl::InvalidArgumentError(
            "no model: give job_id (a SUCCEEDED calibration job) or model_text (a calibrated "
            "model file's text)");
    }
  }

  ServiceContext* ctx_;
};

}  // namespace

std::unique_ptr<grpc::Service> NewCompensationService(ServiceContext* ctx) {
  return std::make_unique<CompensationService>(ctx);
}

}  // namespace calib::server
