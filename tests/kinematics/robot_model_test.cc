#include "calib/kinematics/robot_model.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <numbers>
#include <random>

#include "calib/base/random.h"
#include "calib/base/units.h"
#include "calib/kinematics/forward_kinematics.h"
#include "calib/kinematics/presets.h"

namespace calib::kinematics {
namespace {

// Independent FK: the transform product of Eq. 3 with Eigen's AngleAxis / Translation.
Eigen::Isometry3d ReferenceFk(const RobotModel& m, const std::vector<double>& q) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  for (size_t i = 0; i < m.links.size(); ++i) {
    const Link& l = m.links[i];
    t = t * Eigen::AngleAxisd((l.theta_offset_deg + q[i]) * kDegToRad, Eigen::Vector3d::UnitZ()) *
        Eigen::Translation3d(0, 0, l.d_mm) * Eigen::Translation3d(l.a_mm, 0, 0) *
        Eigen::AngleAxisd(l.alpha_deg * kDegToRad, Eigen::Vector3d::UnitX()) *
        Eigen::AngleAxisd(l.beta_deg * kDegToRad, Eigen::Vector3d::UnitY());
  }
  return t * Eigen::Translation3d(m.tool_mm);
}

TEST(ParameterNames, StableNamesAndIndices) {
  const auto names = ParameterNames(6);
  ASSERT_EQ(names.size(), 33u);
  EXPECT_EQ(names[0], "a1");
  EXPECT_EQ(names[1], "alpha1");
  EXPECT_EQ(names[2], "d1");
  EXPECT_EQ(names[3], "theta1");
  EXPECT_EQ(names[4], "beta1");
  EXPECT_EQ(names[9], "beta2");
  EXPECT_EQ(names[18], "theta4");
  EXPECT_EQ(names[30], "tool_x");
  EXPECT_EQ(names[32], "tool_z");
  for (int i = 0; i < 33; ++i) {
    auto idx = ParameterIndex(names[static_cast<size_t>(i)], 6);
    ASSERT_TRUE(idx.ok());
    EXPECT_EQ(*idx, i);
  }
  auto bad = ParameterIndex("a7", 6);
  EXPECT_EQ(bad.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(bad.status().message().find("a7"), std::string::npos);
  EXPECT_TRUE(ParameterIsAngle(1, 6));
  EXPECT_FALSE(ParameterIsAngle(2, 6));
  EXPECT_STREQ(ParameterUnit(3, 6), "deg");
  EXPECT_STREQ(ParameterUnit(31, 6), "mm");
}

TEST(ParameterNames, GetSetRoundTrip) {
  RobotModel m = Rb5_850();
  for (int i = 0; i < NumParameters(m); ++i) {
    SetParameter(m, i, 1000.0 + i);
  }
  for (int i = 0; i < NumParameters(m); ++i) EXPECT_EQ(GetParameter(m, i), 1000.0 + i);
  EXPECT_EQ(m.links[3].theta_offset_deg, 1000.0 + 18);
  EXPECT_EQ(m.tool_mm.z(), 1032.0);
}

TEST(RobotModel, ValidateNamesTheField) {
  RobotModel m = Rb5_850();
  EXPECT_TRUE(m.Validate().ok());
  m.links[2].d_mm = std::nan("");
  auto s = m.Validate();
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find("link 3"), std::string::npos);
  EXPECT_NE(s.message().find("d_mm"), std::string::npos);
  m = Rb5_850();
  m.links[0].joint_min_deg = 10;
  m.links[0].joint_max_deg = -10;
  EXPECT_FALSE(m.Validate().ok());
  m = Rb5_850();
  m.links.clear();
  EXPECT_FALSE(m.Validate().ok());
}

TEST(ForwardKinematics, MatchesIndependentTransformProduct) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int trial = 0; trial < 50; ++trial) {
    RobotModel m = trial % 2 ? Rb5_850() : Ur5e();
    for (Link& l : m.links) {
      l.a_mm += 50 * u(rng);
      l.d_mm += 50 * u(rng);
      l.alpha_deg += 10 * u(rng);
      l.theta_offset_deg += 10 * u(rng);
      l.beta_deg = 5 * u(rng);
    }
    m.tool_mm += base::DrawVector3(u, rng) * 30;
    std::vector<double> q(6);
    for (double& v : q) v = 180 * u(rng);
    auto pose = ToolPose(m, q);
    ASSERT_TRUE(pose.ok());
    const Eigen::Isometry3d ref = ReferenceFk(m, q);
    EXPECT_LT((pose->matrix() - ref.matrix()).cwiseAbs().maxCoeff(), 1e-9);
    auto pos = ToolPosition(m, q);
    ASSERT_TRUE(pos.ok());
    EXPECT_LT((*pos - ref.translation()).norm(), 1e-9);
    auto frames = LinkFrames(m, q);
    ASSERT_TRUE(frames.ok());
    ASSERT_EQ(frames->size(), 7u);
    auto flange = FlangePose(m, q);
    EXPECT_LT(((*frames)[6].matrix() - flange->matrix()).cwiseAbs().maxCoeff(), 1e-12);
  }
}

TEST(ForwardKinematics, Ur5eZeroConfigurationClosedForm) {
  // Standard D-H UR5e at q = 0: x = a2 + a3, y = -(d4 + d6), z = d1 - d5.
  auto p = ToolPosition(Ur5e(), std::vector<double>(6, 0.0));
  ASSERT_TRUE(p.ok());
  EXPECT_NEAR(p->x(), -817.2, 1e-9);
  EXPECT_NEAR(p->y(), -232.9, 1e-9);
  EXPECT_NEAR(p->z(), 62.8, 1e-9);
}

TEST(ForwardKinematics, Rb5ZeroConfigurationHandDerived) {
  // RB5-850 at q = 0 (theta2 offset -90, theta4 offset +90), derived by hand: links 2 and 3
  // stand straight up (a2 + a3 along +z0 above d1), link 5 adds d5 along +z0, and d4, d6 and
  // the tool's -88 all lie along y0: y = d4 + d6 + tool_z = -110.7 - 94.7 - 88.
  auto pose = ToolPose(Rb5_850(), std::vector<double>(6, 0.0));
  ASSERT_TRUE(pose.ok());
  const Eigen::Vector3d p = pose->translation();
  EXPECT_NEAR(p.x(), 0.0, 1e-9);
  EXPECT_NEAR(p.y(), -293.4, 1e-9);
  EXPECT_NEAR(p.z(), 169.2 + 425 + 392 + 110.7, 1e-9);
  // The flange z axis (the tool direction) is +y0.
  EXPECT_NEAR(pose->linear().col(2).y(), 1.0, 1e-12);
}

TEST(ForwardKinematics, ErrorsAreValues) {
  const RobotModel m = Rb5_850();
  auto r = ToolPose(m, std::vector<double>(5, 0.0));
  EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(r.status().message().find("5 joint values"), std::string::npos);
  std::vector<double> q(6, 0.0);
  q[3] = std::nan("");
  EXPECT_EQ(ToolPosition(m, q).status().code(), absl::StatusCode::kInvalidArgument);
  q[3] = 400;
  auto lim = CheckJointLimits(m, q);
  EXPECT_EQ(lim.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(lim.message().find("q4"), std::string::npos);
  q[3] = 0;
  EXPECT_TRUE(CheckJointLimits(m, q).ok());
}

// Every joint is checked, at both ends: a value exactly at a limit is inside, the next
// double outside is reported with the joint's name.
TEST(ForwardKinematics, JointLimitsOfEveryJoint) {
  RobotModel m = Rb5_850();
  for (int i = 0; i < m.num_joints(); ++i) {
    m.links[static_cast<size_t>(i)].joint_min_deg = -100.0 - 10 * i;
    m.links[static_cast<size_t>(i)].joint_max_deg = 50.0 + 5 * i;
  }
  const std::vector<double> mid = {0, 0, 0, 0, 0, 0};
  ASSERT_TRUE(CheckJointLimits(m, mid).ok());
  for (int i = 0; i < m.num_joints(); ++i) {
    const Link& l = m.links[static_cast<size_t>(i)];
    const std::string name = "joint q" + std::to_string(i + 1) + " ";
    for (double at : {l.joint_min_deg, l.joint_max_deg}) {
      std::vector<double> q = mid;
      q[static_cast<size_t>(i)] = at;
      EXPECT_TRUE(CheckJointLimits(m, q).ok()) << name << "at its limit " << at;
    }
    const double outside[] = {std::nextafter(l.joint_min_deg, -1e9),
                              std::nextafter(l.joint_max_deg, 1e9), l.joint_min_deg - 1,
                              l.joint_max_deg + 1};
    for (double out : outside) {
      std::vector<double> q = mid;
      q[static_cast<size_t>(i)] = out;
      const absl::Status s = CheckJointLimits(m, q);
      EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument) << name << out;
      EXPECT_NE(s.message().find(name), std::string::npos) << s;
      EXPECT_NE(s.message().find("outside its limits"), std::string::npos) << s;
    }
  }
}

TEST(Presets, LookupAndTable) {
  for (const auto& name : PresetNames()) {
    auto m = Preset(name);
    ASSERT_TRUE(m.ok()) << name;
    EXPECT_EQ(m->name, name);
    EXPECT_TRUE(m->Validate().ok());
    EXPECT_EQ(m->num_joints(), 6);
  }
  auto nf = Preset("kuka");
  EXPECT_EQ(nf.status().code(), absl::StatusCode::kNotFound);
  EXPECT_NE(nf.status().message().find("rb5-850"), std::string::npos);
  const RobotModel rb = Rb5_850();
  EXPECT_EQ(rb.links[1].a_mm, 425);
  EXPECT_EQ(rb.links[1].theta_offset_deg, -90);
  EXPECT_EQ(rb.links[3].d_mm, -110.7);
  EXPECT_EQ(rb.tool_mm.z(), -88.0);
  EXPECT_EQ(Rb5_850Table3().links[3].theta_offset_deg, 89.503);
}

}  // namespace
}  // namespace calib::kinematics
