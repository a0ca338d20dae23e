#include "fixture.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "calib/base/units.h"
#include "calib/calibration/calibrate.h"
#include "calib/feature/apex.h"
#include "calib/kinematics/model_file.h"
#include "calib/kinematics/presets.h"
#include "calib/sim/cell.h"
#include "server/convert.h"

namespace calib::report::testing {
namespace {

kinematics::RobotModel OneJointArm(double a_mm) {
  kinematics::RobotModel m;
  m.name = "one-joint";
  m.links.push_back(kinematics::Link{.a_mm = a_mm});
  return m;
}

void SetStats(calib::v1::ErrorStats* s, const std::vector<double>& abs_errors) {
  double sum = 0, sum2 = 0, max = 0;
  for (double e : abs_errors) {
    sum += e;
    sum2 += e * e;
    max = std::max(max, e);
  }
  const double n = static_cast<double>(abs_errors.size());
  s->set_count(static_cast<int>(abs_errors.size()));
  s->set_max_abs_mm(max);
  s->set_mean_abs_mm(n > 0 ? sum / n : 0);
  s->set_rms_mm(n > 0 ? std::sqrt(sum2 / n) : 0);
}

void AddParameter(calib::v1::CalibrationResult* r, const std::string& name, const std::string& unit,
                  double nominal, double value, double std_error, const std::string& reason) {
  calib::v1::ParameterReport* p = r->add_parameters();
  p->set_name(name);
  p->set_unit(unit);
  p->set_nominal(nominal);
  p->set_value(value);
  p->set_delta(value - nominal);
  p->set_std_error(std_error);
  p->set_identified(reason.empty());
  p->set_fixed_reason(reason);
}

// The job fields both fixtures set the same way: a SUCCEEDED job of `session_id`.
void InitSucceededJob(const std::string& job_id, const std::string& session_id,
                      const std::string& display_name, int capture_count, calib::v1::Job* job) {
  job->set_name("jobs/" + job_id);
  job->set_job_id(job_id);
  job->set_session_id(session_id);
  job->set_display_name(display_name);
  job->set_state(calib::v1::JOB_STATE_SUCCEEDED);
  job->set_done(true);
  job->set_attempt(1);
  job->set_capture_count(capture_count);
  job->mutable_create_time()->set_seconds(1700000000);
  job->mutable_start_time()->set_seconds(1700000001);
  job->mutable_end_time()->set_seconds(1700000002);
  job->mutable_request()->set_session_id(session_id);
}

const double kHandJointsDeg[] = {0, 10, 20, 30, 40, 50, 60, 70};

}  // namespace

ReportInput JobData::Input() const {
  ReportInput in;
  in.job = &job;
  in.session = &session;
  in.robot = &robot;
  for (const calib::v1::Capture& c : captures) in.captures.push_back(&c);
  return in;
}

double HandMadeChord(int pose_id) {
  return 2 * std::sin(calib::DegToRad(kHandJointsDeg[pose_id]) / 2);
}

JobData HandMadeJob() {
  JobData d;
  d.session.set_session_id("s-hand");
  d.session.set_display_name("hand-made session");
  d.session.set_robot_model("one-joint");
  d.robot.set_name("one-joint");
  d.robot.set_description("a one-joint test arm");
  for (int k = 0; k < 8; ++k) {
    calib::v1::Capture& c = d.captures.emplace_back();
    c.set_session_id("s-hand");
    c.set_pose_id(k);
    const double q = kHandJointsDeg[k];
    c.add_joints_deg(q);
    c.set_source(calib::v1::CAPTURE_SOURCE_SCAN);
    c.set_point_count(1000 + k);
    if (k == 7) {
      c.set_state(calib::v1::CAPTURE_STATE_REJECTED);
      c.set_rejection_reason("face 2 has 37 points, at least 200 needed");
      continue;
    }
    c.set_state(calib::v1::CAPTURE_STATE_ACCEPTED);
    c.mutable_apex_mm()->set_x(5 + 101 * std::cos(calib::DegToRad(q)));
    c.mutable_apex_mm()->set_y(-3 + 101 * std::sin(calib::DegToRad(q)));
    c.mutable_apex_mm()->set_z(700);
    calib::v1::FeatureResult* f = c.mutable_feature();
    *f->mutable_apex_mm() = c.apex_mm();
    f->set_rms_residual_mm(0.01 * (k + 1));
    f->set_orthogonality_error_deg(0.1);
    f->set_condition_number(1.7);
    f->set_points_used(900 + k);
    f->set_points_in(1000 + k);
    for (int j = 0; j < 3; ++j) f->add_faces()->set_point_count(300);
  }
  calib::v1::Job& job = d.job;
  InitSucceededJob("j-hand", "s-hand", "hand-made job", 8, &job);
  job.mutable_request()->mutable_options()->set_k_folds(2);
  calib::v1::CalibrationResult* r = job.mutable_result();
  r->set_robot_name("one-joint");
  r->set_method(calib::v1::METHOD_LEVENBERG_MARQUARDT);
  r->set_nominal_model_text(kinematics::ModelToYaml(OneJointArm(100)));
  r->set_calibrated_model_text(kinematics::ModelToYaml(OneJointArm(100.5)));
  AddParameter(r, "a1", "mm", 100, 100.5, 0.01, "");
  AddParameter(r, "alpha1", "deg", 0, 0, 0, "zero column");
  AddParameter(r, "d1", "mm", 0, 0, 0, "zero column");
  AddParameter(r, "theta1", "deg", 0, 0.02, 0.005, "");
  AddParameter(r, "beta1", "deg", 0, 0, 0, "zero column");
  AddParameter(r, "tool_x", "mm", 0, 0, 0, "dependent on a1");
  AddParameter(r, "tool_y", "mm", 0, 0, 0, "zero column");
  AddParameter(r, "tool_z", "mm", 0, 0, 0, "zero column");
  std::vector<double> train_before, train_after, test_before, test_after;
  for (int k = 1; k <= 6; ++k) {
    (k <= 4 ? train_before : test_before).push_back(HandMadeChord(k));
    (k <= 4 ? train_after : test_after).push_back(0.5 * HandMadeChord(k));
  }
  SetStats(r->mutable_stats()->mutable_train_before(), train_before);
  SetStats(r->mutable_stats()->mutable_train_after(), train_after);
  SetStats(r->mutable_stats()->mutable_test_before(), test_before);
  SetStats(r->mutable_stats()->mutable_test_after(), test_after);
  for (int i = 0; i < 3; ++i) {
    calib::v1::IterationRecord* it = r->add_history();
    it->set_iteration(i);
    it->set_rms_mm(r->stats().train_before().rms_mm() / (1 + i));
    it->set_test_rms_mm(r->stats().test_before().rms_mm() / (1 + i));
    it->set_accepted(true);
  }
  calib::v1::Diagnostics* dg = r->mutable_diagnostics();
  dg->set_num_poses(7);
  dg->set_num_train_poses(5);
  dg->set_num_test_poses(2);
  dg->set_num_parameters(8);
  dg->set_num_identified(2);
  dg->set_rank(2);
  dg->set_condition_number(3.5);
  dg->set_reference_pose_id(0);
  for (int k : {0, 1, 2, 3, 4}) dg->add_train_pose_ids(k);
  for (int k : {5, 6}) dg->add_test_pose_ids(k);
  r->set_converged(true);
  r->set_termination_reason("relative cost decrease 1e-13 < function_tolerance");
  r->set_iterations(2);
  calib::v1::KFoldStats* kf = r->mutable_kfold();
  kf->set_k(2);
  for (int i = 0; i < 2; ++i) {
    calib::v1::FoldResult* f = kf->add_folds();
    f->add_test_pose_ids(i + 1);
    f->mutable_test_before()->set_rms_mm(0.2 + 0.1 * i);
    f->mutable_test_after()->set_rms_mm(0.1 + 0.05 * i);
    f->set_converged(true);
  }
  return d;
}

void EndUnsuccessfully(calib::v1::JobState state, int code, const std::string& message,
                       JobData* d) {
  d->job.clear_result();
  d->job.set_state(state);
  d->job.mutable_error()->set_code(code);
  d->job.mutable_error()->set_message(message);
}

sim::CellOptions RenderedCellOptions() {
  sim::CellOptions co;
  co.seed = 17;
  co.apex_noise_mm = 0.0;  // the measurement is the feature estimate
  co.render_scans = true;
  co.scan.target_points = 6000;
  co.scan.noise_sigma_mm = 0.02;
  return co;
}

cloud::PointCloud FlatPlate() {
  cloud::PointCloud plate;
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(-40, 40);
  for (int i = 0; i < 3000; ++i) plate.points.emplace_back(u(rng), u(rng), 700.0f);
  return plate;
}

JobData RealRunJob() {
  const sim::CellOptions co = RenderedCellOptions();
  absl::StatusOr<sim::VirtualCell> cell = sim::SimulateCell(co);
  EXPECT_TRUE(cell.ok()) << cell.status();
  JobData d;
  d.session.set_session_id("s-real");
  d.session.set_display_name("virtual RB5-850 cell");
  d.session.set_robot_model(cell->nominal.name);
  d.robot.set_name(cell->nominal.name);
  d.robot.set_description("Rainbow Robotics RB5-850 (nominal)");
  std::vector<calibration::Observation> obs;
  feature::ApexOptions fo;
  fo.jig = co.jig;
  for (size_t k = 0; k < cell->poses.size(); ++k) {
    const sim::CellPose& p = cell->poses[k];
    const auto start = std::chrono::steady_clock::now();
    absl::StatusOr<feature::ApexResult> apex = feature::EstimateApex(p.scan->cloud, fo);
    const double ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    EXPECT_TRUE(apex.ok()) << apex.status();
    calib::v1::Capture& c = d.captures.emplace_back();
    c.set_session_id("s-real");
    c.set_pose_id(static_cast<int>(k));
    for (double q : p.joints_deg) c.add_joints_deg(q);
    c.set_source(calib::v1::CAPTURE_SOURCE_SCAN);
    c.set_state(calib::v1::CAPTURE_STATE_ACCEPTED);
    c.set_point_count(static_cast<int64_t>(p.scan->cloud.size()));
    c.mutable_apex_mm()->set_x(apex->apex_mm.x());
    c.mutable_apex_mm()->set_y(apex->apex_mm.y());
    c.mutable_apex_mm()->set_z(apex->apex_mm.z());
    server::FeatureToProto(*apex, ms, c.mutable_feature());
    obs.push_back({static_cast<int32_t>(k), p.joints_deg, apex->apex_mm, apex->rotation});
  }
  // A scan of a flat plate: the estimator rejects it, with its reason.
  absl::StatusOr<feature::ApexResult> bad = feature::EstimateApex(FlatPlate(), fo);
  EXPECT_FALSE(bad.ok());
  calib::v1::Capture& rejected = d.captures.emplace_back();
  rejected.set_session_id("s-real");
  rejected.set_pose_id(static_cast<int>(cell->poses.size()));
  for (double q : cell->poses.front().joints_deg) rejected.add_joints_deg(q);
  rejected.set_source(calib::v1::CAPTURE_SOURCE_SCAN);
  rejected.set_state(calib::v1::CAPTURE_STATE_REJECTED);
  rejected.set_rejection_reason(std::string(bad.status().message()));
  rejected.set_point_count(3000);

  calibration::CalibrationOptions options;
  options.split.test_fraction = 13.0 / 63.0;
  options.k_folds = 4;
  absl::StatusOr<calibration::CalibrationResult> result =
      calibration::Calibrate(cell->nominal, obs, options);
  EXPECT_TRUE(result.ok()) << result.status();
  calib::v1::Job& job = d.job;
  InitSucceededJob("j-real", "s-real", "RB5-850 virtual cell, seed 17",
                   static_cast<int>(d.captures.size()), &job);
  job.mutable_request()->mutable_options()->set_k_folds(4);
  job.mutable_request()->mutable_split()->set_test_fraction(13.0 / 63.0);
  if (result.ok()) server::ResultToProto(*result, job.mutable_result());
  return d;
}

}  // namespace calib::report::testing
