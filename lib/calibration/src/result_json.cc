#include "calib/calibration/result_json.h"

#include <cmath>
#include <nlohmann/json.hpp>

namespace calib::calibration {
namespace {

using nlohmann::json;

// JSON has no Inf/NaN: write null.
json Num(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

json Stats(const ErrorStats& s) {
  return {{"max_abs_mm", Num(s.max_abs_mm)},
          {"mean_abs_mm", Num(s.mean_abs_mm)},
          {"rms_mm", Num(s.rms_mm)},
          {"count", s.count}};
}

json Model(const kinematics::RobotModel& m) {
  json links = json::array();
  for (const auto& l : m.links) {
    links.push_back({{"a_mm", l.a_mm},
                     {"alpha_deg", l.alpha_deg},
                     {"d_mm", l.d_mm},
                     {"theta_offset_deg", l.theta_offset_deg},
                     {"beta_deg", l.beta_deg},
                     {"joint_min_deg", l.joint_min_deg},
                     {"joint_max_deg", l.joint_max_deg}});
  }
  return {{"name", m.name},
          {"convention", "hayati-dh"},
          {"links", links},
          {"tool_mm", {m.tool_mm.x(), m.tool_mm.y(), m.tool_mm.z()}}};
}

}  // namespace

std::string ToJson(const CalibrationResult& r, int indent) {
  json j;
  j["robot_name"] = r.robot_name;
  j["method"] = MethodName(r.method);
  j["pairs"] = PairModeName(r.pairs);
  j["model"] = ModelName(r.model);
  j["converged"] = r.converged;
  j["termination_reason"] = r.termination_reason;
  j["iterations"] = r.iterations;
  json params = json::array();
  for (const auto& p : r.parameters) {
    params.push_back({{"name", p.name},
                      {"unit", p.unit},
                      {"nominal", Num(p.nominal)},
                      {"value", Num(p.value)},
                      {"delta", Num(p.delta)},
                      {"std_error", Num(p.std_error)},
                      {"identified", p.identified},
                      {"pinned", p.pinned},
                      {"freed", p.freed},
                      {"fixed_reason", p.fixed_reason}});
  }
  j["parameters"] = params;
  j["stats"] = {{"train_before", Stats(r.stats.train_before)},
                {"train_after", Stats(r.stats.train_after)},
                {"test_before", Stats(r.stats.test_before)},
                {"test_after", Stats(r.stats.test_after)}};
  json hist = json::array();
  for (const auto& h : r.history) {
    hist.push_back({{"iteration", h.iteration},
                    {"rms_mm", Num(h.rms_mm)},
                    {"test_rms_mm", Num(h.test_rms_mm)},
                    {"step_norm", Num(h.step_norm)},
                    {"lambda", Num(h.lambda)},
                    {"accepted", h.accepted}});
  }
  j["history"] = hist;
  const Diagnostics& d = r.diagnostics;
  json diag = {{"num_poses", d.num_poses},
               {"num_train_poses", d.num_train_poses},
               {"num_test_poses", d.num_test_poses},
               {"num_residuals", d.num_residuals},
               {"num_parameters", d.num_parameters},
               {"num_identified", d.num_identified},
               {"rank", d.rank},
               {"condition_number", Num(d.condition_number)},
               {"observability_index", Num(d.observability_index)},
               {"noise_sigma_mm", Num(d.noise_sigma_mm)},
               {"reference_pose_id", d.reference_pose_id},
               {"train_pose_ids", d.train_pose_ids},
               {"test_pose_ids", d.test_pose_ids}};
  if (d.scanner_from_base) {
    json rows = json::array();
    for (int i = 0; i < 4; ++i) {
      rows.push_back({d.scanner_from_base->matrix()(i, 0), d.scanner_from_base->matrix()(i, 1),
                      d.scanner_from_base->matrix()(i, 2), d.scanner_from_base->matrix()(i, 3)});
    }
    diag["scanner_from_base"] = rows;
  }
  j["diagnostics"] = diag;
  if (r.kfold) {
    json folds = json::array();
    for (const auto& f : r.kfold->folds) {
      folds.push_back({{"test_pose_ids", f.test_pose_ids},
                       {"test_before", Stats(f.test_before)},
                       {"test_after", Stats(f.test_after)},
                       {"converged", f.converged}});
    }
    j["kfold"] = {{"k", r.kfold->k},
                  {"folds", folds},
                  {"mean_test_rms_before_mm", Num(r.kfold->mean_test_rms_before_mm)},
                  {"mean_test_rms_after_mm", Num(r.kfold->mean_test_rms_after_mm)},
                  {"std_test_rms_after_mm", Num(r.kfold->std_test_rms_after_mm)}};
  }
  j["nominal_model"] = Model(r.nominal_model);
  j["calibrated_model"] = Model(r.calibrated_model);
  return j.dump(indent);
}

}  // namespace calib::calibration
