// calib.v1.PlanningService: pose planning (calib::planning, docs/planning.md). Read-only:
// it computes a plan from the request and the robot registry and stores nothing.
#include <memory>
#include <string>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "calib/base/grpc_status.h"
#include "calib/base/status_macros.h"
#include "calib/planning/plan.h"
#include "calib/v1/planning.grpc.pb.h"
#include "server/convert.h"
#include "server/handler.h"
#include "server/services.h"
#include "server/validation.h"

namespace calib::server {
namespace {

namespace v1 = ::calib::v1;

// A plan runs on the calling gRPC thread: bound its work (docs/planning.md).
constexpr int kMaxCandidates = 50000;
constexpr int kMaxPoses = 500;
constexpr int kMaxRandomSets = 100;

void IndicesToProto(const planning::ObservabilityIndices& i, v1::ObservabilityIndices* out) {
  out->set_o1(i.o1);
  out->set_o2(i.o2);
  out->set_o3(i.o3);
  out->set_o4(i.o4);
  out->set_log_det(i.log_det);
}

// The request's options with the documented defaults for zero (unset) fields.
absl::StatusOr<planning::PlanOptions> OptionsFromRequest(const v1::PlanPosesRequest& req) {
  planning::PlanOptions o;
  const v1::ScannerGeometry& s = req.scanner();
  if (!s.has_position_mm() || !s.has_look_at_mm()) {
    return absl::InvalidArgumentError(
        "scanner.position_mm and scanner.look_at_mm are required (the scanner's rough place "
        "and a point it looks at, robot base frame, mm)");
  }
  o.scanner.position_mm = Vec3FromProto(s.position_mm());
  o.scanner.look_at_mm = Vec3FromProto(s.look_at_mm());
  if (s.working_distance_mm() != 0) o.scanner.working_distance_mm = s.working_distance_mm();
  if (s.fov_width_mm() != 0) o.scanner.fov_width_mm = s.fov_width_mm();
  if (s.fov_height_mm() != 0) o.scanner.fov_height_mm = s.fov_height_mm();
  if (s.depth_mm() != 0) o.scanner.depth_mm = s.depth_mm();
  const v1::PlanOptions& p = req.options();
  if (p.num_poses() <= 0) {
    return absl::InvalidArgumentError(
        absl::StrCat("options.num_poses is required (at least 4), got ", p.num_poses()));
  }
  o.num_poses = p.num_poses();
  if (p.max_incidence_deg() != 0) o.max_incidence_deg = p.max_incidence_deg();
  if (p.num_candidates() != 0) o.num_candidates = p.num_candidates();
  if (p.min_joint_spacing_deg() != 0) o.min_joint_spacing_deg = p.min_joint_spacing_deg();
  if (p.seed() != 0) o.seed = p.seed();
  if (p.apex_noise_mm() != 0) o.apex_noise_mm = p.apex_noise_mm();
  if (p.num_random_sets() != 0) o.num_random_sets = p.num_random_sets();
  if (p.link_radius_mm() != 0) o.link_radius_mm = p.link_radius_mm();
  if (p.jig_leg_length_mm() != 0) o.jig_leg_length_mm = p.jig_leg_length_mm();
  if (o.num_candidates > kMaxCandidates || o.num_poses > kMaxPoses ||
      o.num_random_sets > kMaxRandomSets) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "options: this server plans at most %d candidates, %d poses and %d random sets per "
        "call (got %d, %d, %d)",
        kMaxCandidates, kMaxPoses, kMaxRandomSets, o.num_candidates, o.num_poses,
        o.num_random_sets));
  }
  RETURN_IF_ERROR(o.Validate());
  return o;
}

void ResultToProto(const planning::PlanResult& r, double apex_noise_mm,
                   v1::PlanPosesResponse* resp) {
  for (size_t i = 0; i < r.poses.size(); ++i) {
    v1::PlannedPose* p = resp->add_poses();
    p->set_pose_id(static_cast<int>(i + 1));
    for (double q : r.poses[i].joints_deg) p->add_joints_deg(q);
    Vec3ToProto(r.poses[i].apex_mm, p->mutable_apex_mm());
    p->set_max_incidence_deg(r.poses[i].max_incidence_deg);
  }
  resp->set_num_candidates(r.num_candidates);
  resp->set_num_feasible(r.num_feasible);
  v1::RejectionCounts* rej = resp->mutable_rejected();
  rej->set_ik_failed(r.rejected.ik_failed);
  rej->set_joint_limits(r.rejected.joint_limits);
  rej->set_outside_volume(r.rejected.outside_volume);
  rej->set_incidence(r.rejected.incidence);
  rej->set_self_collision(r.rejected.self_collision);
  rej->set_too_close(r.rejected.too_close);
  for (const std::string& n : r.identifiable) resp->add_identifiable_parameters(n);
  IndicesToProto(r.chosen, resp->mutable_chosen());
  IndicesToProto(r.random_mean, resp->mutable_random_mean());
  resp->set_num_random_sets(r.num_random_sets);
  for (size_t i = 0; i < r.predicted.size(); ++i) {
    v1::PredictedStdError* e = resp->add_predicted();
    e->set_name(r.predicted[i].name);
    e->set_unit(r.predicted[i].unit);
    e->set_std_error(r.predicted[i].std_error);
    if (i < r.predicted_random.size()) e->set_random_std_error(r.predicted_random[i].std_error);
  }
  resp->set_apex_noise_mm(apex_noise_mm);
}

class PlanningService final : public v1::PlanningService::Service {
 public:
  explicit PlanningService(ServiceContext* ctx) : ctx_(ctx) {}

  grpc::Status PlanPoses(grpc::ServerContext* context, const v1::PlanPosesRequest* req,
                         v1::PlanPosesResponse* resp) override {
    return Serve(*ctx_, context, *req, Access::Any(), [&] { return Plan(*req, resp); });
  }

 private:
  absl::Status Plan(const v1::PlanPosesRequest& req, v1::PlanPosesResponse* resp) {
    RETURN_IF_ERROR(
        RequireNonEmpty(req.robot_name(), "robot_name", "ListRobotModels lists the names"));
    ASSIGN_OR_RETURN(const planning::PlanOptions options, OptionsFromRequest(req));
    ASSIGN_OR_RETURN(const RegisteredModel robot, ctx_->robots->Get(req.robot_name()));
    ASSIGN_OR_RETURN(const planning::PlanResult result, planning::PlanPoses(robot.model, options));
    ResultToProto(result, options.apex_noise_mm, resp);
    return absl::OkStatus();
  }

  ServiceContext* ctx_;
};

}  // namespace

std::unique_ptr<grpc::Service> NewPlanningService(ServiceContext* ctx) {
  return std::make_unique<PlanningService>(ctx);
}

}  // namespace calib::server
