// Conversions between the libraries' types and calib.v1 messages (server/convert.h).
#include "server/convert.h"

#include <utility>
#include <vector>

#include "calib/kinematics/model_file.h"
#include "calib/kinematics/presets.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"

namespace calib::server {
namespace {

using ::testing::HasSubstr;
namespace v1 = ::calib::v1;

TEST(ToErrorStatus, KeepsCodeAndMessage) {
  v1::ErrorStatus e;
  ToErrorStatus(absl::FailedPreconditionError("too few"), &e);
  EXPECT_EQ(e.code(), 9);  // google.rpc.Code FAILED_PRECONDITION
  EXPECT_EQ(e.message(), "too few");
}

absl::StatusOr<calibration::CalibrationOptions> Options(const v1::CalibrationOptions& options) {
  v1::SubmitCalibrationRequest req;
  *req.mutable_options() = options;
  return OptionsFromProto(req);
}

TEST(OptionsFromProto, UnsetEnumsKeepTheLibraryDefaults) {
  absl::StatusOr<calibration::CalibrationOptions> o = Options({});
  ASSERT_TRUE(o.ok()) << o.status();
  const calibration::CalibrationOptions defaults;
  EXPECT_EQ(o->method, defaults.method);
  EXPECT_EQ(o->pairs, defaults.pairs);
  EXPECT_EQ(o->model, defaults.model);
  EXPECT_EQ(o->loss, defaults.loss);
  EXPECT_EQ(o->method, calibration::Method::kLevenbergMarquardt);
  EXPECT_EQ(o->pairs, calibration::PairMode::kAllPairs);
  EXPECT_EQ(o->model, calibration::MeasurementModel::kDistance);
  EXPECT_EQ(o->loss, calibration::Loss::kNone);
}

// For each (API value, library value): options with `set(value)` convert to `get` ==
// the library value.
template <typename Proto, typename Lib, typename Get>
void ExpectMapping(void (v1::CalibrationOptions::*set)(Proto), Get get,
                   const std::vector<std::pair<Proto, Lib>>& expected) {
  for (const auto& [proto, lib] : expected) {
    v1::CalibrationOptions p;
    (p.*set)(proto);
    absl::StatusOr<calibration::CalibrationOptions> o = Options(p);
    ASSERT_TRUE(o.ok()) << o.status();
    EXPECT_EQ(get(*o), lib) << proto;
  }
}

TEST(OptionsFromProto, EveryEnumValueMapsToTheLibrarysValue) {
  using calibration::CalibrationOptions;
  using calibration::Loss;
  using calibration::MeasurementModel;
  using calibration::Method;
  using calibration::PairMode;
  ExpectMapping<v1::Method, Method>(&v1::CalibrationOptions::set_method,
                                    [](const CalibrationOptions& o) { return o.method; },
                                    {{v1::METHOD_LEVENBERG_MARQUARDT, Method::kLevenbergMarquardt},
                                     {v1::METHOD_PAPER, Method::kPaper}});
  ExpectMapping<v1::PairMode, PairMode>(&v1::CalibrationOptions::set_pairs,
                                        [](const CalibrationOptions& o) { return o.pairs; },
                                        {{v1::PAIR_MODE_ALL_PAIRS, PairMode::kAllPairs},
                                         {v1::PAIR_MODE_REFERENCE_POSE, PairMode::kReferencePose}});
  ExpectMapping<v1::MeasurementModel, MeasurementModel>(
      &v1::CalibrationOptions::set_model, [](const CalibrationOptions& o) { return o.model; },
      {{v1::MEASUREMENT_MODEL_DISTANCE, MeasurementModel::kDistance},
       {v1::MEASUREMENT_MODEL_POSITION, MeasurementModel::kPosition},
       {v1::MEASUREMENT_MODEL_POSE, MeasurementModel::kPose}});
  ExpectMapping<v1::Loss, Loss>(&v1::CalibrationOptions::set_loss,
                                [](const CalibrationOptions& o) { return o.loss; },
                                {{v1::LOSS_NONE, Loss::kNone},
                                 {v1::LOSS_HUBER, Loss::kHuber},
                                 {v1::LOSS_CAUCHY, Loss::kCauchy}});
}

TEST(OptionsFromProto, ThePaperMethodPairsWithTheReferencePoseUnlessToldOtherwise) {
  v1::CalibrationOptions p;
  p.set_method(v1::METHOD_PAPER);
  EXPECT_EQ(Options(p)->pairs, calibration::PairMode::kReferencePose);
  p.set_pairs(v1::PAIR_MODE_ALL_PAIRS);
  EXPECT_EQ(Options(p)->pairs, calibration::PairMode::kAllPairs);
}

TEST(OptionsFromProto, UnknownEnumValuesNameTheField) {
  v1::CalibrationOptions method;
  method.set_method(static_cast<v1::Method>(77));
  EXPECT_EQ(Options(method).status().message(), "options.method 77 is not a known Method");
  v1::CalibrationOptions pairs;
  pairs.set_pairs(static_cast<v1::PairMode>(9));
  EXPECT_EQ(Options(pairs).status().message(), "options.pairs 9 is not a known PairMode");
  v1::CalibrationOptions model;
  model.set_model(static_cast<v1::MeasurementModel>(5));
  EXPECT_EQ(Options(model).status().message(), "options.model 5 is not a known MeasurementModel");
  v1::CalibrationOptions loss;
  loss.set_loss(static_cast<v1::Loss>(-1));
  EXPECT_EQ(Options(loss).status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(Options(loss).status().message(), HasSubstr("options.loss -1"));
}

TEST(ResultToProto, EnumsMapBackAndNoSecondSchemaIsFilled) {
  calibration::CalibrationResult r;
  r.method = calibration::Method::kPaper;
  r.pairs = calibration::PairMode::kReferencePose;
  r.model = calibration::MeasurementModel::kPosition;
  v1::CalibrationResult out;
  ResultToProto(r, &out);
  EXPECT_EQ(out.method(), v1::METHOD_PAPER);
  EXPECT_EQ(out.pairs(), v1::PAIR_MODE_REFERENCE_POSE);
  EXPECT_EQ(out.model(), v1::MEASUREMENT_MODEL_POSITION);
  EXPECT_TRUE(out.result_json().empty());  // deprecated: the message itself is the result
  r.method = calibration::Method::kLevenbergMarquardt;
  r.pairs = calibration::PairMode::kAllPairs;
  r.model = calibration::MeasurementModel::kDistance;
  ResultToProto(r, &out);
  EXPECT_EQ(out.method(), v1::METHOD_LEVENBERG_MARQUARDT);
  EXPECT_EQ(out.pairs(), v1::PAIR_MODE_ALL_PAIRS);
  EXPECT_EQ(out.model(), v1::MEASUREMENT_MODEL_DISTANCE);
}

TEST(ResultToProto, CorrelationIsRowMajorOverTheIdentifiedParameters) {
  calibration::CalibrationResult r;
  v1::CalibrationResult out;
  ResultToProto(r, &out);
  EXPECT_FALSE(out.has_parameter_correlation());  // nothing identified: nothing to say
  r.parameter_correlation.names = {"a2", "theta2", "beta2"};
  r.parameter_correlation.rho.resize(3, 3);
  r.parameter_correlation.rho << 1, 0.5, -0.9, 0.5, 1, 0.1, -0.9, 0.1, 1;
  r.parameter_correlation.rho(0, 1) = 0.25;  // not symmetric: the layout shows
  ResultToProto(r, &out);
  ASSERT_EQ(out.parameter_correlation().parameters_size(), 3);
  EXPECT_EQ(out.parameter_correlation().parameters(2), "beta2");
  ASSERT_EQ(out.parameter_correlation().rho_size(), 9);
  EXPECT_EQ(out.parameter_correlation().rho(1), 0.25);  // row 0, column 1
  EXPECT_EQ(out.parameter_correlation().rho(3), 0.5);   // row 1, column 0
  EXPECT_EQ(out.parameter_correlation().rho(6), -0.9);  // row 2, column 0
}

}  // namespace
}  // namespace calib::server

namespace calib::server {
namespace {

TEST(ModelToProto, JointTypesLimitsInTheirUnitsAndTheBase) {
  kinematics::RobotModel m = kinematics::Rb5_850();
  m.links[0].joint_type = kinematics::JointType::kPrismatic;
  m.links[0].joint_min_mm = -5;
  m.links[0].joint_max_mm = 900;
  m.links[1].joint_min_deg = -120;
  calib::v1::RobotModel p;
  ModelToProto(m, false, "d", &p);
  EXPECT_EQ(p.links(0).joint_type(), calib::v1::JOINT_TYPE_PRISMATIC);
  EXPECT_EQ(p.links(0).joint_min_mm(), -5);
  EXPECT_EQ(p.links(0).joint_max_mm(), 900);
  EXPECT_EQ(p.links(0).joint_max_deg(), 0);  // not a revolute joint's limit
  EXPECT_EQ(p.links(1).joint_type(), calib::v1::JOINT_TYPE_REVOLUTE);
  EXPECT_EQ(p.links(1).joint_min_deg(), -120);
  EXPECT_FALSE(p.has_base_xyz_mm());  // identity base: not set
  m.base_xyz_mm = {1, 2, 3};
  m.base_rpy_deg = {0, 0, 90};
  calib::v1::RobotModel q;
  ModelToProto(m, false, "d", &q);
  EXPECT_EQ(q.base_xyz_mm().y(), 2);
  EXPECT_EQ(q.base_rpy_deg().z(), 90);
  // model_text carries the same model.
  auto back = kinematics::ParseModelYaml(q.model_text());
  ASSERT_TRUE(back.ok()) << back.status();
  EXPECT_EQ(back->links[0].joint_type, kinematics::JointType::kPrismatic);
  EXPECT_EQ(back->base_xyz_mm, m.base_xyz_mm);
}

}  // namespace
}  // namespace calib::server
