// URDF import and export. The reference is the URDF's own transform chain, computed here
// from urdfdom's joint origins and axes at random (seeded) joint values; the import code
// only sees the zero pose and builds D-H frames from the axes, so the two agree only if
// the conversion is right.
#include <gtest/gtest.h>
#include <urdf_model/joint.h>
#include <urdf_model/link.h>
#include <urdf_model/model.h>
#include <urdf_parser/urdf_parser.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "calib/base/random.h"
#include "calib/kinematics/forward_kinematics.h"
#include "calib/kinematics/presets.h"
#include "calib/urdf/urdf_export.h"
#include "calib/urdf/urdf_import.h"
#include "support/random_arm.h"
#include "support/urdf_chain.h"

namespace calib::urdf {
namespace {

using Eigen::Isometry3d;
using Eigen::Vector3d;
using kinematics::JointType;
using kinematics::RobotModel;

constexpr double kPi = 3.14159265358979323846;

std::string ReadData(const std::string& name) {
  std::ifstream in(std::string(URDF_DATA_DIR) + "/" + name);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// The URDF chain base -> tip, its moving joints in order.
struct Chain {
  ::urdf::ModelInterfaceSharedPtr model;
  std::vector<::urdf::JointConstSharedPtr> joints;  // every joint, base to tip
  std::vector<::urdf::JointConstSharedPtr> moving;
};

Chain ChainOf(const std::string& xml, const std::string& base, const std::string& tip) {
  Chain c;
  c.model = ::urdf::parseURDF(xml);
  EXPECT_NE(c.model, nullptr);
  if (c.model == nullptr) return c;
  c.joints = testing::UrdfJoints(*c.model, base, tip);
  for (const auto& j : c.joints) {
    if (j->type != ::urdf::Joint::FIXED) c.moving.push_back(j);
  }
  return c;
}

Isometry3d UrdfTipPose(const Chain& c, const std::vector<double>& q) {
  return testing::UrdfChainPose(c.joints, q);
}

std::vector<double> RandomJoints(const RobotModel& m, std::mt19937_64& rng) {
  std::vector<double> q;
  for (const kinematics::Link& l : m.links) {
    const double lo = std::max(l.joint_min(), l.prismatic() ? -1000.0 : -360.0);
    const double hi = std::min(l.joint_max(), l.prismatic() ? 1000.0 : 360.0);
    q.push_back(std::uniform_real_distribution<double>(lo, hi)(rng));
  }
  return q;
}

// FK of the imported model equals the URDF's chain at random joints: the tip origin is the
// tool point and the flange z axis is the tip's z axis.
void ExpectImportReproducesChain(const std::string& file, const std::string& base,
                                 const std::string& tip, int seed) {
  const std::string xml = ReadData(file);
  auto model = ModelFromUrdf(xml, base, tip);
  ASSERT_TRUE(model.ok()) << model.status();
  const Chain chain = ChainOf(xml, base, tip);
  ASSERT_EQ(static_cast<int>(chain.moving.size()), model->num_joints());
  std::mt19937_64 rng(static_cast<uint64_t>(seed));
  double worst = 0;
  for (int trial = 0; trial < 200; ++trial) {
    const std::vector<double> q = RandomJoints(*model, rng);
    const Isometry3d want = UrdfTipPose(chain, q);
    const Isometry3d got = *kinematics::ToolPose(*model, q);
    const double err = (got.translation() - want.translation()).norm();
    worst = std::max(worst, err);
    EXPECT_LT(err, 1e-8) << file << " trial " << trial;
    EXPECT_LT((got.linear().col(2) - want.linear().col(2)).norm(), 1e-10) << file;
  }
  ::testing::Test::RecordProperty(file + "_worst_mm", std::to_string(worst));
}

TEST(UrdfImport, Rb5LikeArmMatchesTheUrdfChainAndThePreset) {
  ExpectImportReproducesChain("rb5_850.urdf", "world", "jig_apex", 1);
  auto m = LoadUrdfModel(std::string(URDF_DATA_DIR) + "/rb5_850.urdf", "world", "jig_apex");
  ASSERT_TRUE(m.ok()) << m.status();
  EXPECT_EQ(m->name, "rb5-850-urdf");
  EXPECT_FALSE(m->has_base());  // joint 1 is the base z axis
  // The URDF was written from the preset's geometry (same base frame, same zero pose), so
  // the tool points agree everywhere.
  std::mt19937_64 rng(2);
  for (int trial = 0; trial < 100; ++trial) {
    const std::vector<double> q = RandomJoints(*m, rng);
    EXPECT_LT(
        (*kinematics::ToolPosition(*m, q) - *kinematics::ToolPosition(kinematics::Rb5_850(), q))
            .norm(),
        1e-9);
  }
  EXPECT_NEAR(m->links[2].joint_max_deg, 160.0, 1e-9);  // the elbow's 2.79 rad limit
}

TEST(UrdfImport, Ur5eLikeArmMatchesTheUrdfChainAndThePublishedDh) {
  ExpectImportReproducesChain("ur5e.urdf", "base_link", "tool0", 3);
  auto m = ModelFromUrdf(ReadData("ur5e.urdf"), "base_link", "tool0");
  ASSERT_TRUE(m.ok()) << m.status();
  EXPECT_EQ(m->links[5].joint_min_deg, -360);  // continuous
  // Same arm as the ur5e preset (UR's D-H) up to the base frame (ROS turns base_link by
  // pi): every distance between two tool points agrees.
  std::mt19937_64 rng(4);
  std::vector<Vector3d> a, b;
  for (int trial = 0; trial < 40; ++trial) {
    const std::vector<double> q = RandomJoints(*m, rng);
    a.push_back(*kinematics::ToolPosition(*m, q));
    b.push_back(*kinematics::ToolPosition(kinematics::Ur5e(), q));
  }
  for (size_t i = 1; i < a.size(); ++i) {
    EXPECT_NEAR((a[i] - a[0]).norm(), (b[i] - b[0]).norm(), 1e-5) << i;
  }
}

TEST(UrdfImport, PrismaticChainWithFixedAdaptersMatchesTheUrdfChain) {
  ExpectImportReproducesChain("track_arm.urdf", "floor", "tip", 5);
  auto m = ModelFromUrdf(ReadData("track_arm.urdf"), "floor", "tip");
  ASSERT_TRUE(m.ok()) << m.status();
  ASSERT_EQ(m->num_joints(), 4);
  EXPECT_EQ(m->links[0].joint_type, JointType::kPrismatic);
  EXPECT_EQ(m->links[2].joint_type, JointType::kRevolute);
  EXPECT_NEAR(m->links[0].joint_max_mm, 3500, 1e-9);
  EXPECT_NEAR(m->links[1].joint_min_mm, -200, 1e-9);
  EXPECT_TRUE(m->has_base());  // the rail is not the floor's z axis
}

TEST(UrdfImport, SubChainsAndNearlyParallelAxes) {
  // A chain that starts mid-arm, and an arm whose axes 2 and 3 are 0.2 deg from parallel
  // (Hayati's beta, no far-away common normal).
  ExpectImportReproducesChain("rb5_850.urdf", "upper_arm", "wrist3", 6);
  std::string xml = ReadData("rb5_850.urdf");
  const std::string from = "<origin xyz=\"0 0 0.425\" rpy=\"0 0 0\"/>";
  ASSERT_NE(xml.find(from), std::string::npos);
  xml.replace(xml.find(from), from.size(), "<origin xyz=\"0 0 0.425\" rpy=\"0.0035 0 0\"/>");
  auto m = ModelFromUrdf(xml, "world", "jig_apex");
  ASSERT_TRUE(m.ok()) << m.status();
  EXPECT_LT(std::abs(m->links[1].d_mm), 1e-9);
  EXPECT_GT(std::abs(m->links[1].alpha_deg) + std::abs(m->links[1].beta_deg), 0.1);
  const Chain chain = ChainOf(xml, "world", "jig_apex");
  std::mt19937_64 rng(8);
  for (int trial = 0; trial < 50; ++trial) {
    const std::vector<double> q = RandomJoints(*m, rng);
    EXPECT_LT(
        (kinematics::ToolPose(*m, q)->translation() - UrdfTipPose(chain, q).translation()).norm(),
        1e-8);
  }
}

struct ErrorCase {
  std::string name;
  std::string xml;
  std::string base, tip;
  std::string message;
};

std::string Robot(const std::string& body) {
  return "<?xml version=\"1.0\"?><robot name=\"r\"><link name=\"a\"/><link name=\"b\"/>"
         "<link name=\"c\"/>" +
         body + "</robot>";
}

std::string Joint(const std::string& name, const std::string& type, const std::string& parent,
                  const std::string& child, const std::string& extra = "") {
  return "<joint name=\"" + name + "\" type=\"" + type + "\"><parent link=\"" + parent +
         "\"/><child link=\"" + child + "\"/><axis xyz=\"0 0 1\"/>" +
         "<limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/>" + extra + "</joint>";
}

TEST(UrdfImport, ErrorsNameTheLinkOrJoint) {
  const std::vector<ErrorCase> cases = {
      {"parse failure", ReadData("broken.urdf"), "base", "arm", "the URDF does not parse"},
      {"not xml", "this is not xml", "a", "b", "the URDF does not parse"},
      {"no base link", ReadData("ur5e.urdf"), "base", "tool0", "no link 'base' (the base link"},
      {"no tip link", ReadData("ur5e.urdf"), "base_link", "tool1", "no link 'tool1' (the tip"},
      {"not a chain", Robot(Joint("ab", "revolute", "a", "b") + Joint("ac", "revolute", "a", "c")),
       "b", "c", "link 'b' is not an ancestor of link 'c'"},
      {"reversed", ReadData("ur5e.urdf"), "tool0", "base_link", "is not an ancestor"},
      {"floating", Robot(Joint("ab", "floating", "a", "b") + Joint("bc", "revolute", "b", "c")),
       "a", "c", "joint 'ab' ('a' -> 'b') is floating"},
      {"planar", Robot(Joint("ab", "revolute", "a", "b") + Joint("bc", "planar", "b", "c")), "a",
       "c", "joint 'bc' ('b' -> 'c') is planar"},
      {"mimic",
       Robot(Joint("ab", "revolute", "a", "b") +
             Joint("bc", "revolute", "b", "c", "<mimic joint=\"ab\" multiplier=\"2\"/>")),
       "a", "c", "joint 'bc' ('b' -> 'c') mimics joint 'ab'"},
      {"no moving joint", Robot(Joint("ab", "fixed", "a", "b") + Joint("bc", "fixed", "b", "c")),
       "a", "c", "has no moving joint"},
      {"same link", ReadData("ur5e.urdf"), "tool0", "tool0", "has no moving joint"},
      {"empty tip", ReadData("ur5e.urdf"), "base_link", "", "--base LINK --tip LINK"},
  };
  for (const ErrorCase& c : cases) {
    auto m = ModelFromUrdf(c.xml, c.base, c.tip);
    ASSERT_FALSE(m.ok()) << c.name;
    EXPECT_EQ(m.status().code(), absl::StatusCode::kInvalidArgument) << c.name;
    EXPECT_NE(m.status().message().find(c.message), std::string::npos)
        << c.name << ": " << m.status().message();
  }
  EXPECT_EQ(LoadUrdfModel("/nonexistent/x.urdf", "a", "b").status().code(),
            absl::StatusCode::kNotFound);
}

TEST(UrdfExport, ReloadedUrdfReproducesTheModelsForwardKinematics) {
  std::mt19937_64 rng(21);
  std::vector<RobotModel> models = {kinematics::Rb5_850Table3(), kinematics::Ur5e()};
  for (int n = 1; n <= 8; ++n)
    models.push_back(testing::RandomArm(rng, n,
                                        {.name = "exported & <escaped>",
                                         .prismatic_probability = 0.35,
                                         .random_base = n % 2 == 0,
                                         .finite_limits = true}));
  for (const RobotModel& m : models) {
    const std::string xml = ModelToUrdf(m);
    const Chain chain = ChainOf(xml, "base_link", "tool");
    ASSERT_NE(chain.model, nullptr) << xml;
    EXPECT_EQ(chain.model->getName(), m.name);
    ASSERT_EQ(static_cast<int>(chain.moving.size()), m.num_joints());
    for (int i = 0; i < m.num_joints(); ++i) {
      const auto& j = chain.moving[static_cast<size_t>(i)];
      const kinematics::Link& l = m.links[static_cast<size_t>(i)];
      EXPECT_EQ(j->type, l.prismatic() ? ::urdf::Joint::PRISMATIC : ::urdf::Joint::REVOLUTE);
      const double scale = l.prismatic() ? 1000.0 : 180.0 / kPi;
      EXPECT_NEAR(j->limits->lower * scale, l.joint_min(), 1e-9);
      EXPECT_NEAR(j->limits->upper * scale, l.joint_max(), 1e-9);
    }
    for (int trial = 0; trial < 50; ++trial) {
      const std::vector<double> q = RandomJoints(m, rng);
      const Isometry3d want = *kinematics::ToolPose(m, q);
      const Isometry3d got = UrdfTipPose(chain, q);
      EXPECT_LT((got.translation() - want.translation()).norm(), 1e-8) << m.name;
      EXPECT_LT((got.linear() - want.linear()).norm(), 1e-12) << m.name;
    }
    // And back through the importer: the same tool points.
    auto back = ModelFromUrdf(xml, "base_link", "tool");
    ASSERT_TRUE(back.ok()) << back.status();
    for (int trial = 0; trial < 20; ++trial) {
      const std::vector<double> q = RandomJoints(m, rng);
      EXPECT_LT((*kinematics::ToolPosition(*back, q) - *kinematics::ToolPosition(m, q)).norm(),
                1e-8);
    }
  }
}

TEST(UrdfExport, SaveWritesTheFile) {
  const std::string path = std::string(::testing::TempDir()) + "/rb5.urdf";
  ASSERT_TRUE(SaveUrdf(path, kinematics::Rb5_850()).ok());
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  EXPECT_EQ(ss.str(), ModelToUrdf(kinematics::Rb5_850()));
  EXPECT_EQ(SaveUrdf("/nonexistent/dir/x.urdf", kinematics::Rb5_850()).code(),
            absl::StatusCode::kNotFound);
}

}  // namespace
}  // namespace calib::urdf
