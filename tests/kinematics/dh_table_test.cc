// The D-H table export: read back with yaml-cpp and a CSV split, every value and unit
// column equals the model's, and a model rebuilt from the table has the same FK.
#include "calib/kinematics/dh_table.h"

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "absl/strings/str_split.h"
#include "calib/kinematics/forward_kinematics.h"
#include "calib/kinematics/presets.h"

namespace calib::kinematics {
namespace {

RobotModel Mixed() {
  RobotModel m = Rb5_850Table3();
  m.name = "mixed \"arm\"";
  m.links[0].joint_type = JointType::kPrismatic;
  m.links[0].joint_min_mm = -5;
  m.links[0].joint_max_mm = 1200.5;
  m.links[3].joint_min_deg = -170;
  m.base_xyz_mm = {1, 2, 3};
  m.base_rpy_deg = {4, 5, 6};
  return m;
}

TEST(DhTable, YamlReadsBackToTheSameModel) {
  const RobotModel m = Mixed();
  const YAML::Node root = YAML::Load(DhTableYaml(m));
  EXPECT_EQ(root["robot"].as<std::string>(), m.name);
  RobotModel back;
  back.name = m.name;
  for (int k = 0; k < 3; ++k) {
    back.tool_mm[k] = root["tool_mm"][k].as<double>();
    back.base_xyz_mm[k] = root["base_xyz_mm"][k].as<double>();
    back.base_rpy_deg[k] = root["base_rpy_deg"][k].as<double>();
  }
  ASSERT_EQ(root["joints"].size(), m.links.size());
  for (size_t i = 0; i < m.links.size(); ++i) {
    const YAML::Node j = root["joints"][i];
    EXPECT_EQ(j["joint"].as<int>(), static_cast<int>(i) + 1);
    Link l;
    l.joint_type = j["joint_type"].as<std::string>() == "prismatic" ? JointType::kPrismatic
                                                                    : JointType::kRevolute;
    EXPECT_EQ(l.joint_type, m.links[i].joint_type);
    l.a_mm = j["a_mm"].as<double>();
    l.alpha_deg = j["alpha_deg"].as<double>();
    l.d_mm = j["d_mm"].as<double>();
    l.theta_offset_deg = j["theta_offset_deg"].as<double>();
    l.beta_deg = j["beta_deg"].as<double>();
    if (l.prismatic()) {
      EXPECT_FALSE(j["joint_min_deg"]);
      l.joint_min_mm = j["joint_min_mm"].as<double>();
      l.joint_max_mm = j["joint_max_mm"].as<double>();
    } else {
      EXPECT_FALSE(j["joint_min_mm"]);
      l.joint_min_deg = j["joint_min_deg"].as<double>();
      l.joint_max_deg = j["joint_max_deg"].as<double>();
    }
    EXPECT_EQ(l.joint_min(), m.links[i].joint_min());
    EXPECT_EQ(l.joint_max(), m.links[i].joint_max());
    back.links.push_back(l);
  }
  EXPECT_EQ(GetParameters(back), GetParameters(m));
  const std::vector<double> q = {100, 20, -30, 40, 50, -60};
  EXPECT_EQ(ToolPose(back, q)->matrix(), ToolPose(m, q)->matrix());
}

TEST(DhTable, CsvHasUnitColumnsAndOneRowPerJoint) {
  const RobotModel m = Mixed();
  const std::string csv = DhTableCsv(m);
  std::vector<std::string> lines = absl::StrSplit(csv, '\n', absl::SkipEmpty());
  ASSERT_EQ(lines.size(), m.links.size() + 1);
  EXPECT_EQ(lines[0],
            "joint,joint_type,a_mm,alpha_deg,d_mm,theta_offset_deg,beta_deg,joint_min_deg,"
            "joint_max_deg,joint_min_mm,joint_max_mm");
  for (size_t i = 0; i < m.links.size(); ++i) {
    const std::vector<std::string> f = absl::StrSplit(lines[i + 1], ',');
    ASSERT_EQ(f.size(), 11u) << lines[i + 1];
    const Link& l = m.links[i];
    EXPECT_EQ(f[0], std::to_string(i + 1));
    EXPECT_EQ(f[1], l.prismatic() ? "prismatic" : "revolute");
    EXPECT_EQ(std::stod(f[2]), l.a_mm);
    EXPECT_EQ(std::stod(f[3]), l.alpha_deg);
    EXPECT_EQ(std::stod(f[4]), l.d_mm);
    EXPECT_EQ(std::stod(f[5]), l.theta_offset_deg);
    EXPECT_EQ(std::stod(f[6]), l.beta_deg);
    if (l.prismatic()) {
      EXPECT_TRUE(f[7].empty() && f[8].empty());
      EXPECT_EQ(std::stod(f[9]), l.joint_min_mm);
      EXPECT_EQ(std::stod(f[10]), l.joint_max_mm);
    } else {
      EXPECT_EQ(std::stod(f[7]), l.joint_min_deg);
      EXPECT_EQ(std::stod(f[8]), l.joint_max_deg);
      EXPECT_TRUE(f[9].empty() && f[10].empty());
    }
  }
}

TEST(DhTable, SaveChoosesTheFormatByExtension) {
  const std::string dir = ::testing::TempDir();
  const RobotModel m = Mixed();
  for (const std::string name : {"t.csv", "t.yaml", "T.YML"}) {
    ASSERT_TRUE(SaveDhTable(dir + "/" + name, m).ok()) << name;
    std::ifstream in(dir + "/" + name);
    std::stringstream ss;
    ss << in.rdbuf();
    EXPECT_EQ(ss.str(), name == "t.csv" ? DhTableCsv(m) : DhTableYaml(m)) << name;
  }
  const absl::Status s = SaveDhTable(dir + "/t.txt", m);
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find(".yaml, .yml or .csv"), std::string::npos);
  EXPECT_EQ(SaveDhTable("/nonexistent/dir/t.csv", m).code(), absl::StatusCode::kNotFound);
}

}  // namespace
}  // namespace calib::kinematics
