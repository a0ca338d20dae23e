#include "calib/kinematics/model_file.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>

#include "calib/kinematics/presets.h"

namespace calib::kinematics {
namespace {

void ExpectSame(const RobotModel& a, const RobotModel& b) {
  EXPECT_EQ(a.name, b.name);
  ASSERT_EQ(a.num_joints(), b.num_joints());
  for (int i = 0; i < NumParameters(a); ++i) {
    EXPECT_EQ(GetParameter(a, i), GetParameter(b, i)) << ParameterName(i, a.num_joints());
  }
  for (int i = 0; i < a.num_joints(); ++i) {
    EXPECT_EQ(a.links[static_cast<size_t>(i)].joint_min_deg,
              b.links[static_cast<size_t>(i)].joint_min_deg);
    EXPECT_EQ(a.links[static_cast<size_t>(i)].joint_max_deg,
              b.links[static_cast<size_t>(i)].joint_max_deg);
  }
}

TEST(ModelFile, YamlAndJsonRoundTripExactly) {
  RobotModel m = Rb5_850Table3();
  m.links[2].beta_deg = 0.1234567890123456789;
  m.links[4].joint_min_deg = -170.5;
  auto y = ParseModelYaml(ModelToYaml(m));
  ASSERT_TRUE(y.ok()) << y.status();
  ExpectSame(m, *y);
  auto j = ParseModelJson(ModelToJson(m));
  ASSERT_TRUE(j.ok()) << j.status();
  ExpectSame(m, *j);
}

// Names are written escaped: quotes, backslashes and control characters survive the YAML
// round trip byte for byte (found by fuzz_model_yaml: a name with '"' made unreadable
// YAML); bytes that are not UTF-8 do not stop the JSON writer.
TEST(ModelFile, AnyNameSurvivesTheRoundTrip) {
  RobotModel m = Rb5_850();
  m.name = std::string("cell \"7\" \\ tab\there\x01\x7f end");
  auto y = ParseModelYaml(ModelToYaml(m));
  ASSERT_TRUE(y.ok()) << y.status() << "\n" << ModelToYaml(m);
  EXPECT_EQ(y->name, m.name);
  auto j = ParseModelJson(ModelToJson(m));
  ASSERT_TRUE(j.ok()) << j.status();
  EXPECT_EQ(j->name, m.name);
  m.name = std::string("bad \xff\xfe utf-8");
  y = ParseModelYaml(ModelToYaml(m));
  ASSERT_TRUE(y.ok()) << y.status();
  EXPECT_EQ(y->name, m.name);
  j = ParseModelJson(ModelToJson(m));
  ASSERT_TRUE(j.ok()) << j.status();
  EXPECT_EQ(j->name, "bad \xef\xbf\xbd\xef\xbf\xbd utf-8");  // U+FFFD for each bad byte
}

TEST(ModelFile, HandWrittenYamlWithDefaults) {
  auto m = ParseModelYaml(R"(
name: two-link
links:
  - {a_mm: 300, alpha_deg: 0}
  - a_mm: 200
    d_mm: 10
    joint_min_deg: -90
    joint_max_deg: 90
tool_mm: [1, 2, 3]
)");
  ASSERT_TRUE(m.ok()) << m.status();
  EXPECT_EQ(m->num_joints(), 2);
  EXPECT_EQ(m->links[1].d_mm, 10);
  EXPECT_EQ(m->links[0].joint_max_deg, 360);
  EXPECT_EQ(m->links[1].joint_min_deg, -90);
  EXPECT_EQ(m->tool_mm.y(), 2);
}

TEST(ModelFile, ErrorsNameLineAndField) {
  auto typo = ParseModelYaml("name: x\nlinks:\n  - {a_mm: 1}\n  - {a_nm: 2}\n");
  ASSERT_EQ(typo.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(typo.status().message().find("links[1]"), std::string::npos) << typo.status();
  EXPECT_NE(typo.status().message().find("a_nm"), std::string::npos);
  EXPECT_NE(typo.status().message().find("line 4"), std::string::npos) << typo.status();

  auto bad_num = ParseModelYaml("links:\n  - {a_mm: abc}\n");
  EXPECT_EQ(bad_num.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(bad_num.status().message().find("line 2"), std::string::npos) << bad_num.status();

  auto syntax = ParseModelYaml("links: [\n  {a_mm: 1\n");
  EXPECT_EQ(syntax.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(syntax.status().message().find("line"), std::string::npos);

  auto no_links = ParseModelYaml("name: x\n");
  EXPECT_EQ(no_links.status().code(), absl::StatusCode::kInvalidArgument);

  auto json_syntax = ParseModelJson("{\n \"links\": [\n {\"a_mm\": 1,}\n]}");
  EXPECT_EQ(json_syntax.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(json_syntax.status().message().find("line 3"), std::string::npos)
      << json_syntax.status();

  auto json_type = ParseModelJson(R"({"links": [{"d_mm": "12"}]})");
  EXPECT_EQ(json_type.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(json_type.status().message().find("links[0].d_mm"), std::string::npos);

  auto limits = ParseModelJson(R"({"links": [{"joint_min_deg": 10, "joint_max_deg": -10}]})");
  EXPECT_EQ(limits.status().code(), absl::StatusCode::kInvalidArgument);

  auto tool = ParseModelYaml("links: [{a_mm: 1}]\ntool_mm: [1, 2]\n");
  EXPECT_EQ(tool.status().code(), absl::StatusCode::kInvalidArgument);
}

TEST(ModelFile, FilesAndPresets) {
  const auto dir = std::filesystem::temp_directory_path() / "calib_model_file_test";
  std::filesystem::create_directories(dir);
  for (const char* ext : {".yaml", ".json"}) {
    const std::string path = (dir / (std::string("m") + ext)).string();
    ASSERT_TRUE(SaveModelFile(path, Ur5e()).ok());
    auto m = LoadModelFile(path);
    ASSERT_TRUE(m.ok()) << m.status();
    ExpectSame(Ur5e(), *m);
    auto via = LoadModel(path);
    ASSERT_TRUE(via.ok());
  }
  EXPECT_EQ(LoadModelFile((dir / "missing.yaml").string()).status().code(),
            absl::StatusCode::kNotFound);
  EXPECT_EQ(SaveModelFile((dir / "m.txt").string(), Ur5e()).code(),
            absl::StatusCode::kInvalidArgument);
  auto p = LoadModel("rb5-850");
  ASSERT_TRUE(p.ok());
  EXPECT_EQ(p->name, "rb5-850");
  EXPECT_EQ(LoadModel("no-such-robot").status().code(), absl::StatusCode::kNotFound);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace calib::kinematics
