#include "calib/sim/dataset.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "calib/cloud/scan_io.h"
#include "calib/kinematics/model_file.h"

namespace calib::sim {
namespace {

namespace fs = std::filesystem;

class DatasetTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("calib_dataset_test_" +
            std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  void Write(const std::string& name, const std::string& text) {
    fs::create_directories((dir_ / name).parent_path());
    std::ofstream(dir_ / name) << text;
  }
  absl::Status ReadStatus() { return ReadDataset(dir_.string()).status(); }
  fs::path dir_;
};

TEST_F(DatasetTest, SimulatedCellRoundTripsExactly) {
  CellOptions o;
  o.num_poses = 20;
  o.joint_noise_deg = 0.005;
  auto cell = SimulateCell(o);
  ASSERT_TRUE(cell.ok());
  ASSERT_TRUE(WriteCellDataset(dir_.string(), *cell).ok());
  auto ds = ReadDataset(dir_.string());
  ASSERT_TRUE(ds.ok()) << ds.status();
  ASSERT_EQ(ds->poses.size(), 20u);
  for (size_t i = 0; i < 20; ++i) {
    EXPECT_EQ(ds->poses[i].pose_id, cell->poses[i].pose_id);
    EXPECT_EQ(ds->poses[i].joints_deg, cell->poses[i].joints_deg);
    ASSERT_TRUE(ds->poses[i].apex_mm.has_value());
    EXPECT_EQ(*ds->poses[i].apex_mm, cell->poses[i].measured_apex_mm);
    EXPECT_TRUE(ds->poses[i].scan_file.empty());
  }
  auto truth = kinematics::LoadModelFile((dir_ / "truth" / "true_model.yaml").string());
  ASSERT_TRUE(truth.ok()) << truth.status();
  EXPECT_EQ(truth->links[3].theta_offset_deg, cell->true_model.links[3].theta_offset_deg);
  EXPECT_TRUE(fs::exists(dir_ / "truth" / "truth.csv"));
  EXPECT_TRUE(fs::exists(dir_ / "truth" / "scanner_from_base.txt"));
}

TEST_F(DatasetTest, WritesAndReadsScans) {
  CellOptions o;
  o.num_poses = 3;
  o.render_scans = true;
  o.scan.target_points = 2000;
  auto cell = SimulateCell(o);
  ASSERT_TRUE(cell.ok());
  ASSERT_TRUE(WriteCellDataset(dir_.string(), *cell).ok());
  auto ds = ReadDataset(dir_.string());
  ASSERT_TRUE(ds.ok()) << ds.status();
  for (size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(ds->poses[i].scan_file, "scans/" + cell->poses[i].pose_id + ".ply");
    auto scan = cloud::ReadScan((dir_ / ds->poses[i].scan_file).string());
    ASSERT_TRUE(scan.ok()) << scan.status();
    EXPECT_EQ(scan->size(), cell->poses[i].scan->cloud.size());
  }
}

TEST_F(DatasetTest, HandWrittenFiles) {
  Write("scans/a.xyz", "0 0 0\n");
  Write("poses.csv", "# my cell\npose, scan, q1, q2\n a , scans/a.xyz, 10, 20\nb,,30,40\n\n");
  Write("points.csv", "pose,x_mm,y_mm,z_mm\nb,1,2,3\n");
  auto ds = ReadDataset(dir_.string());
  ASSERT_TRUE(ds.ok()) << ds.status();
  ASSERT_EQ(ds->poses.size(), 2u);
  EXPECT_EQ(ds->poses[0].pose_id, "a");
  EXPECT_EQ(ds->poses[0].scan_file, "scans/a.xyz");
  EXPECT_EQ(ds->poses[0].joints_deg, (std::vector<double>{10, 20}));
  EXPECT_FALSE(ds->poses[0].apex_mm.has_value());
  EXPECT_EQ(*ds->poses[1].apex_mm, Eigen::Vector3d(1, 2, 3));
}

TEST_F(DatasetTest, PointsOnly) {
  Write("points.csv", "pose,x_mm,y_mm,z_mm,q1_deg,q2_deg,q3_deg\np1,1,2,3,4,5,6\np2,7,8,9,1,2,3\n");
  auto ds = ReadDataset(dir_.string());
  ASSERT_TRUE(ds.ok()) << ds.status();
  ASSERT_EQ(ds->poses.size(), 2u);
  EXPECT_EQ(ds->poses[1].joints_deg, (std::vector<double>{1, 2, 3}));
  // Round trip through the writer.
  ASSERT_TRUE(WriteDataset((dir_ / "copy").string(), *ds).ok());
  auto again = ReadDataset((dir_ / "copy").string());
  ASSERT_TRUE(again.ok()) << again.status();
  EXPECT_EQ(again->poses[0].joints_deg, ds->poses[0].joints_deg);
  EXPECT_EQ(*again->poses[0].apex_mm, *ds->poses[0].apex_mm);
}

TEST_F(DatasetTest, ErrorsNameFileAndLine) {
  EXPECT_EQ(ReadDataset((dir_ / "missing").string()).status().code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(ReadStatus().code(), absl::StatusCode::kNotFound);  // neither file

  Write("poses.csv", "pose,scan,q1_deg,q3_deg\n");
  EXPECT_NE(ReadStatus().message().find("expected 'q2_deg'"), std::string::npos) << ReadStatus();

  Write("poses.csv", "pose,scan,q1_deg\np1,,1\np2,,abc\n");
  auto s = ReadStatus();
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find("line 3"), std::string::npos) << s;
  EXPECT_NE(s.message().find("'abc'"), std::string::npos) << s;

  Write("poses.csv", "pose,scan,q1_deg\np1,,1\np1,,2\n");
  EXPECT_NE(ReadStatus().message().find("duplicate pose 'p1'"), std::string::npos);

  Write("poses.csv", "pose,scan,q1_deg\np1,,1,5\n");
  EXPECT_NE(ReadStatus().message().find("line 2: 4 fields"), std::string::npos) << ReadStatus();

  Write("poses.csv", "pose,scan,q1_deg\np1,../etc/passwd,1\n");
  EXPECT_NE(ReadStatus().message().find("relative"), std::string::npos) << ReadStatus();

  Write("poses.csv", "pose,scan,q1_deg\np1,scans/nope.ply,1\n");
  EXPECT_NE(ReadStatus().message().find("does not exist"), std::string::npos) << ReadStatus();

  Write("poses.csv", "pose,scan,q1_deg\np1,,1\n");
  Write("points.csv", "pose,x_mm,y_mm,z_mm,q1_deg\np1,0,0,0,2\n");
  EXPECT_NE(ReadStatus().message().find("differs from poses.csv"), std::string::npos)
      << ReadStatus();

  Write("points.csv", "pose,x_mm,y_mm,z_mm\np9,0,0,0\n");
  EXPECT_NE(ReadStatus().message().find("no joint values"), std::string::npos) << ReadStatus();

  Write("points.csv", "pose,x,y,z\n");
  EXPECT_NE(ReadStatus().message().find("pose,x_mm,y_mm,z_mm"), std::string::npos);

  Write("points.csv", "pose,x_mm,y_mm,z_mm\np1,0,nan,0\n");
  EXPECT_NE(ReadStatus().message().find("not a finite number"), std::string::npos) << ReadStatus();
}

}  // namespace
}  // namespace calib::sim
