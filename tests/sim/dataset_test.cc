// WriteCellDataset: a simulated cell as a dataset directory plus its ground truth, read
// back with calib::dataset.
#include "calib/sim/dataset.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "calib/cloud/scan_io.h"
#include "calib/dataset/dataset.h"
#include "calib/kinematics/model_file.h"
#include "dataset/temp_dir.h"

namespace calib::sim {
namespace {

namespace fs = std::filesystem;

using CellDatasetTest = testing::DatasetDirTest;

TEST_F(CellDatasetTest, SimulatedCellRoundTripsExactly) {
  CellOptions o;
  o.num_poses = 20;
  o.joint_noise_deg = 0.005;
  auto cell = SimulateCell(o);
  ASSERT_TRUE(cell.ok());
  ASSERT_TRUE(WriteCellDataset(dir_.string(), *cell).ok());
  auto ds = dataset::ReadDataset(dir_.string());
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
  EXPECT_TRUE(fs::exists(dir_ / "truth" / "scanner_from_base.txt"));
  // The files keep the simulator's text ids.
  EXPECT_EQ(Read("poses.csv").rfind("pose,scan,q1_deg,q2_deg,q3_deg,q4_deg,q5_deg,q6_deg\n", 0),
            0u);
  EXPECT_NE(Read("poses.csv").find("\np001,,"), std::string::npos);
  EXPECT_NE(Read("points.csv").find("\np020,"), std::string::npos);
  // truth.csv: the points.csv format with the true apexes and true joints.
  const std::string truth_csv = Read("truth/truth.csv");
  EXPECT_EQ(truth_csv.rfind("pose,x_mm,y_mm,z_mm,q1_deg,", 0), 0u) << truth_csv.substr(0, 80);
  fs::create_directories(dir_ / "t");
  fs::copy_file(dir_ / "truth" / "truth.csv", dir_ / "t" / "points.csv");
  auto t = dataset::ReadDataset((dir_ / "t").string());
  ASSERT_TRUE(t.ok()) << t.status();
  ASSERT_EQ(t->poses.size(), 20u);
  EXPECT_EQ(t->poses[4].pose_id, 5);
  EXPECT_EQ(*t->poses[4].apex_mm, cell->poses[4].true_apex_mm);
  EXPECT_EQ(t->poses[4].joints_deg, cell->poses[4].true_joints_deg);
}

TEST_F(CellDatasetTest, WritesAndReadsScans) {
  CellOptions o;
  o.num_poses = 3;
  o.render_scans = true;
  o.scan.target_points = 2000;
  auto cell = SimulateCell(o);
  ASSERT_TRUE(cell.ok());
  ASSERT_TRUE(WriteCellDataset(dir_.string(), *cell).ok());
  auto ds = dataset::ReadDataset(dir_.string());
  ASSERT_TRUE(ds.ok()) << ds.status();
  const char* const kNames[] = {"scans/p001.ply", "scans/p002.ply", "scans/p003.ply"};
  for (size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(ds->poses[i].scan_file, kNames[i]);
    auto scan = cloud::ReadScan((dir_ / ds->poses[i].scan_file).string());
    ASSERT_TRUE(scan.ok()) << scan.status();
    EXPECT_EQ(scan->size(), cell->poses[i].scan->cloud.size());
  }
}

}  // namespace
}  // namespace calib::sim
