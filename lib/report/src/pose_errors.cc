#include "pose_errors.h"

#include <Eigen/Core>
#include <cmath>
#include <map>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "calib/base/status_macros.h"
#include "calib/kinematics/forward_kinematics.h"
#include "calib/kinematics/model_file.h"
#include "calib/kinematics/robot_model.h"
#include "html.h"

namespace calib::report::internal {
namespace {

absl::StatusOr<kinematics::RobotModel> ParseModel(const std::string& text, const char* which) {
  absl::StatusOr<kinematics::RobotModel> m = !text.empty() && text.front() == '{'
                                                 ? kinematics::ParseModelJson(text)
                                                 : kinematics::ParseModelYaml(text);
  if (!m.ok()) {
    return absl::InvalidArgumentError(
        absl::StrCat("the result's ", which, " model text does not parse: ", m.status().message()));
  }
  return m;
}

Eigen::Vector3d Apex(const calib::v1::Capture& c) {
  return {c.apex_mm().x(), c.apex_mm().y(), c.apex_mm().z()};
}

std::vector<double> Joints(const calib::v1::Capture& c) {
  return {c.joints_deg().begin(), c.joints_deg().end()};
}

// Compares the recomputed RMS of one set with the result's statistics.
void CheckStats(const std::vector<PoseError>& poses, bool test, const calib::v1::ErrorStats& want,
                const char* set, std::vector<std::string>* warnings) {
  double sum2 = 0;
  int n = 0;
  for (const PoseError& p : poses) {
    if (p.test != test) continue;
    sum2 += p.after_mm * p.after_mm;
    ++n;
  }
  const double rms = n > 0 ? std::sqrt(sum2 / n) : 0.0;
  if (n != want.count() || std::abs(rms - want.rms_mm()) > 1e-6 + 1e-4 * want.rms_mm()) {
    warnings->push_back(absl::StrCat("recomputed ", set, " errors (", n, " poses, RMS after ",
                                     Num(rms, 6), " mm) differ from the result's (", want.count(),
                                     " poses, ", Num(want.rms_mm(), 6),
                                     " mm): the captures changed since the job ran?"));
  }
}

}  // namespace

absl::StatusOr<PoseErrors> ComputePoseErrors(
    const calib::v1::CalibrationResult& result,
    const std::vector<const calib::v1::Capture*>& captures) {
  ASSIGN_OR_RETURN(const kinematics::RobotModel nominal,
                   ParseModel(result.nominal_model_text(), "nominal"));
  ASSIGN_OR_RETURN(const kinematics::RobotModel calibrated,
                   ParseModel(result.calibrated_model_text(), "calibrated"));
  std::map<int, const calib::v1::Capture*> by_id;
  for (const calib::v1::Capture* c : captures) {
    if (c->state() == calib::v1::CAPTURE_STATE_ACCEPTED) by_id[c->pose_id()] = c;
  }
  const calib::v1::Diagnostics& d = result.diagnostics();
  PoseErrors out;
  out.reference_pose_id = d.reference_pose_id();
  const auto ref_it = by_id.find(d.reference_pose_id());
  if (ref_it == by_id.end()) {
    return absl::FailedPreconditionError(absl::StrCat("the reference pose ", d.reference_pose_id(),
                                                      " has no accepted capture in the input"));
  }
  const calib::v1::Capture& ref = *ref_it->second;
  ASSIGN_OR_RETURN(const Eigen::Vector3d ref_nominal,
                   kinematics::ToolPosition(nominal, Joints(ref)));
  ASSIGN_OR_RETURN(const Eigen::Vector3d ref_calibrated,
                   kinematics::ToolPosition(calibrated, Joints(ref)));
  std::vector<int> missing;
  for (bool test : {false, true}) {
    for (int id : test ? d.test_pose_ids() : d.train_pose_ids()) {
      if (id == d.reference_pose_id()) continue;
      const auto it = by_id.find(id);
      if (it == by_id.end()) {
        missing.push_back(id);
        continue;
      }
      PoseError e;
      e.pose_id = id;
      e.test = test;
      e.joints_deg = Joints(*it->second);
      const double measured = (Apex(*it->second) - Apex(ref)).norm();
      ASSIGN_OR_RETURN(const Eigen::Vector3d p_nominal,
                       kinematics::ToolPosition(nominal, e.joints_deg));
      ASSIGN_OR_RETURN(const Eigen::Vector3d p_calibrated,
                       kinematics::ToolPosition(calibrated, e.joints_deg));
      e.before_mm = measured - (p_nominal - ref_nominal).norm();
      e.after_mm = measured - (p_calibrated - ref_calibrated).norm();
      out.poses.push_back(std::move(e));
    }
  }
  if (!missing.empty()) {
    out.warnings.push_back(absl::StrCat(missing.size(),
                                        " poses of the split have no accepted capture in the "
                                        "input (first: ",
                                        missing.front(), "); they are left out"));
  }
  CheckStats(out.poses, false, result.stats().train_after(), "training", &out.warnings);
  CheckStats(out.poses, true, result.stats().test_after(), "held-out", &out.warnings);
  return out;
}

}  // namespace calib::report::internal
