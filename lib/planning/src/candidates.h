// Private: candidate generation (plan.h step 1).
#ifndef CALIB_PLANNING_SRC_CANDIDATES_H_
#define CALIB_PLANNING_SRC_CANDIDATES_H_

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <vector>

#include "absl/status/statusor.h"
#include "calib/kinematics/robot_model.h"
#include "calib/planning/options.h"
#include "calib/planning/plan.h"

namespace calib::planning::internal {

struct Candidate {
  std::vector<double> joints_deg;
  Eigen::Vector3d apex_mm = Eigen::Vector3d::Zero();
  double max_incidence_deg = 0.0;
};

struct CandidatePool {
  std::vector<Candidate> feasible;
  RejectionCounts rejected;
};

// kinematics::SolveToolPoseIk of the tool pose (apex position + flange rotation) from the
// start values in `q`, 100 steps to 1e-6 mm; true when it converged or ended within 1e-4 mm
// and 1e-7 rad.
bool SolveCandidateIk(const kinematics::RobotModel& model, const Eigen::Isometry3d& target,
                      std::vector<double>* q);

// Each joint moved by multiples of 360 deg to the value nearest 0 within its limits.
void WrapJoints(const kinematics::RobotModel& model, std::vector<double>* q);

absl::StatusOr<CandidatePool> GenerateCandidates(const kinematics::RobotModel& model,
                                                 const PlanOptions& options,
                                                 const Eigen::Matrix3d& flange_to_jig);

}  // namespace calib::planning::internal

#endif  // CALIB_PLANNING_SRC_CANDIDATES_H_
