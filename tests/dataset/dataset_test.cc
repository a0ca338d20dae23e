#include "calib/dataset/dataset.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "temp_dir.h"

namespace calib::dataset {
namespace {

namespace fs = std::filesystem;

class DatasetTest : public testing::DatasetDirTest {
 protected:
  absl::Status ReadStatus() { return ReadDataset(dir_.string()).status(); }
};

TEST_F(DatasetTest, HandWrittenFiles) {
  Write("scans/a.xyz", "0 0 0\n");
  Write("poses.csv", "# my cell\npose, scan, q1, q2\n a1 , scans/a.xyz, 10, 20\nb2,,30,40\n\n");
  Write("points.csv", "pose,x_mm,y_mm,z_mm\nb2,1,2,3\n");
  auto ds = ReadDataset(dir_.string());
  ASSERT_TRUE(ds.ok()) << ds.status();
  ASSERT_EQ(ds->poses.size(), 2u);
  EXPECT_EQ(ds->poses[0].pose_id, 1);
  EXPECT_EQ(ds->poses[0].scan_file, "scans/a.xyz");
  EXPECT_EQ(ds->poses[0].joints_deg, (std::vector<double>{10, 20}));
  EXPECT_FALSE(ds->poses[0].apex_mm.has_value());
  EXPECT_EQ(ds->poses[1].pose_id, 2);
  EXPECT_EQ(*ds->poses[1].apex_mm, Eigen::Vector3d(1, 2, 3));
}

// A marker column: one row per marker of a pose (marker 0 is the apex); the writer writes
// the same rows back; ReadCaptureSources sends the markers with the apex.
TEST_F(DatasetTest, PointsWithAMarkerColumn) {
  Write("poses.csv", "pose,scan,q1,q2\np001,,10,20\np002,,30,40\n");
  Write("points.csv",
        "pose,x_mm,y_mm,z_mm,marker\np001,1,2,3,0\np001,4,5,6,2\np001,7,8,9,1\np002,1,1,1,0\n");
  auto ds = ReadDataset(dir_.string());
  ASSERT_TRUE(ds.ok()) << ds.status();
  ASSERT_EQ(ds->poses.size(), 2u);
  EXPECT_EQ(*ds->poses[0].apex_mm, Eigen::Vector3d(1, 2, 3));
  ASSERT_EQ(ds->poses[0].markers.size(), 2u);
  EXPECT_EQ(ds->poses[0].markers[0].marker, 2);
  EXPECT_EQ(ds->poses[0].markers[0].position_mm, Eigen::Vector3d(4, 5, 6));
  EXPECT_EQ(ds->poses[0].markers[1].marker, 1);
  EXPECT_TRUE(ds->poses[1].markers.empty());
  const fs::path out = dir_ / "copy";
  ASSERT_TRUE(WriteDataset(out.string(), *ds).ok());
  EXPECT_EQ(Read("copy/points.csv"),
            "pose,x_mm,y_mm,z_mm,marker,q1_deg,q2_deg\np001,1,2,3,0,10,20\np001,4,5,6,2,10,20\n"
            "p001,7,8,9,1,10,20\np002,1,1,1,0,30,40\n");
  auto sources = ReadCaptureSources(dir_.string());
  ASSERT_TRUE(sources.ok()) << sources.status();
  ASSERT_EQ((*sources)[0].markers.size(), 2u);
  EXPECT_EQ((*sources)[0].markers[1].position_mm, Eigen::Vector3d(7, 8, 9));

  // Points alone, with joints on every row: the markers' rows must agree on them.
  fs::remove(dir_ / "poses.csv");
  Write("points.csv", "pose,x_mm,y_mm,z_mm,marker,q1\n5,1,2,3,0,10\n5,4,5,6,1,10\n");
  ds = ReadDataset(dir_.string());
  ASSERT_TRUE(ds.ok()) << ds.status();
  ASSERT_EQ(ds->poses.size(), 1u);
  EXPECT_EQ(ds->poses[0].markers.size(), 1u);

  auto error = [&](const std::string& points) {
    Write("points.csv", points);
    return std::string(ReadStatus().message());
  };
  EXPECT_NE(error("pose,x_mm,y_mm,z_mm,marker,q1\n5,1,2,3,0,10\n5,4,5,6,1,11\n")
                .find("points.csv line 3: pose '5' q1_deg = 11 differs from points.csv line 2"),
            std::string::npos);
  EXPECT_NE(error("pose,x_mm,y_mm,z_mm,marker,q1\n5,1,2,3,0,10\n5,4,5,6,0,10\n")
                .find("line 3: pose '5' marker 0 is also on line 2"),
            std::string::npos);
  EXPECT_NE(error("pose,x_mm,y_mm,z_mm,marker,q1\n5,1,2,3,-1,10\n")
                .find("marker '-1' is not an integer >= 0"),
            std::string::npos);
  EXPECT_NE(error("pose,x_mm,y_mm,z_mm,marker,q1\n5,1,2,3,1,10\n")
                .find("pose '5' has markers but no marker 0 row"),
            std::string::npos);
  // Without the column, a second row of a pose is a duplicate, as before.
  EXPECT_NE(error("pose,x_mm,y_mm,z_mm,q1\n5,1,2,3,10\n5,4,5,6,10\n").find("duplicate pose '5'"),
            std::string::npos);
}

// A scan upload carries no markers: a pose with both is an error unless the points are sent.
TEST_F(DatasetTest, CaptureSourcesRefuseAScanWithMarkers) {
  Write("scans/a.xyz", "0 0 0\n");
  Write("poses.csv", "pose,scan,q1\np001,scans/a.xyz,10\n");
  Write("points.csv", "pose,x_mm,y_mm,z_mm,marker\np001,1,2,3,0\np001,4,5,6,1\n");
  auto sources = ReadCaptureSources(dir_.string());
  EXPECT_EQ(sources.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(sources.status().message().find("--use-points"), std::string::npos);
  sources = ReadCaptureSources(dir_.string(), /*prefer_points=*/true);
  ASSERT_TRUE(sources.ok()) << sources.status();
  EXPECT_TRUE((*sources)[0].scan_path.empty());
  EXPECT_EQ((*sources)[0].markers.size(), 1u);
}

TEST_F(DatasetTest, PoseIdIsTheNumberInTheId) {
  EXPECT_EQ(*ParsePoseId("p007"), 7);
  EXPECT_EQ(*ParsePoseId("12"), 12);
  EXPECT_EQ(*ParsePoseId("0"), 0);
  EXPECT_EQ(*ParsePoseId("pose-3"), 3);
  EXPECT_EQ(*ParsePoseId("p2147483647"), 2147483647);
  for (const char* bad : {"", "home", "p7a", "2147483648", "p12345678901"}) {
    EXPECT_EQ(ParsePoseId(bad).status().code(), absl::StatusCode::kInvalidArgument) << bad;
  }
  EXPECT_EQ(PoseIdText(7), "p007");
  EXPECT_EQ(PoseIdText(64), "p064");
  EXPECT_EQ(PoseIdText(1234), "p1234");
  for (std::int32_t id : {0, 5, 999, 1000, 2147483647}) EXPECT_EQ(*ParsePoseId(PoseIdText(id)), id);
}

// Before, one id without a number silently renumbered every pose by row ("p001" became 0,
// and points.csv then added a 65th pose): now it is an error naming the file and line.
TEST_F(DatasetTest, AnIdWithoutANumberIsAnError) {
  std::string poses = "pose,scan,q1_deg\n";
  std::string points = "pose,x_mm,y_mm,z_mm\n";
  for (int k = 1; k <= 64; ++k) {
    poses += PoseIdText(k) + ",," + std::to_string(k) + "\n";
    points += PoseIdText(k) + ",1,2,3\n";
  }
  Write("poses.csv", poses + "home,,0.5\n");
  Write("points.csv", points);
  const absl::Status s = ReadStatus();
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument) << s;
  EXPECT_NE(s.message().find("poses.csv line 66"), std::string::npos) << s;
  EXPECT_NE(s.message().find("'home' has no number"), std::string::npos) << s;
  EXPECT_EQ(ReadCaptureSources(dir_.string()).status().code(), absl::StatusCode::kInvalidArgument);

  Write("poses.csv", poses);
  Write("points.csv", points + "extra,4,5,6\n");
  EXPECT_NE(ReadStatus().message().find("points.csv line 66: pose id 'extra' has no number"),
            std::string::npos)
      << ReadStatus();

  // Without the bad row: 64 poses numbered 1..64, each with its apex.
  Write("points.csv", points);
  auto ds = ReadDataset(dir_.string());
  ASSERT_TRUE(ds.ok()) << ds.status();
  ASSERT_EQ(ds->poses.size(), 64u);
  for (int k = 0; k < 64; ++k) {
    EXPECT_EQ(ds->poses[static_cast<size_t>(k)].pose_id, k + 1);
    EXPECT_TRUE(ds->poses[static_cast<size_t>(k)].apex_mm.has_value());
  }
}

TEST_F(DatasetTest, TwoIdsWithTheSameNumberAreAnError) {
  Write("poses.csv", "pose,scan,q1_deg\np1,,1\np001,,2\n");
  absl::Status s = ReadStatus();
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find("poses.csv line 3: pose 'p001' has the same number 1 as pose 'p1'"),
            std::string::npos)
      << s;
  Write("poses.csv", "pose,scan,q1_deg\np1,,1\n");
  Write("points.csv", "pose,x_mm,y_mm,z_mm\np001,1,2,3\n");
  s = ReadStatus();
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find("points.csv line 2: pose 'p001' has the same number 1"),
            std::string::npos)
      << s;
  Write("points.csv", "pose,x_mm,y_mm,z_mm,q1_deg\n7,1,2,3,4\np07,1,2,3,5\n");
  EXPECT_NE(ReadStatus().message().find("line 3: pose 'p07' has the same number 7"),
            std::string::npos)
      << ReadStatus();
}

TEST_F(DatasetTest, PointsOnlyRoundTripsThroughTheWriter) {
  Write("points.csv", "pose,x_mm,y_mm,z_mm,q1_deg,q2_deg,q3_deg\np1,1,2,3,4,5,6\n12,7,8,9,1,2,3\n");
  auto ds = ReadDataset(dir_.string());
  ASSERT_TRUE(ds.ok()) << ds.status();
  ASSERT_EQ(ds->poses.size(), 2u);
  EXPECT_EQ(ds->poses[1].pose_id, 12);
  EXPECT_EQ(ds->poses[1].joints_deg, (std::vector<double>{1, 2, 3}));
  ASSERT_TRUE(WriteDataset((dir_ / "copy").string(), *ds).ok());
  EXPECT_EQ(Read("copy/poses.csv"), "pose,scan,q1_deg,q2_deg,q3_deg\np001,,4,5,6\np012,,1,2,3\n");
  EXPECT_EQ(Read("copy/points.csv"),
            "pose,x_mm,y_mm,z_mm,q1_deg,q2_deg,q3_deg\np001,1,2,3,4,5,6\np012,7,8,9,1,2,3\n");
  auto again = ReadDataset((dir_ / "copy").string());
  ASSERT_TRUE(again.ok()) << again.status();
  ASSERT_EQ(again->poses.size(), 2u);
  for (size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(again->poses[i].pose_id, ds->poses[i].pose_id);
    EXPECT_EQ(again->poses[i].joints_deg, ds->poses[i].joints_deg);
    EXPECT_EQ(*again->poses[i].apex_mm, *ds->poses[i].apex_mm);
  }
}

TEST_F(DatasetTest, PosesCsvAloneIsADatasetWithEmptyScans) {
  Dataset ds;
  for (int i = 1; i <= 2; ++i) {
    Pose p;
    p.pose_id = i;
    p.joints_deg = {0.1 * i, -179.5, 33.000000000000007};
    ds.poses.push_back(p);
  }
  ASSERT_TRUE(WritePosesCsv((dir_ / "poses.csv").string(), ds).ok());
  EXPECT_EQ(Read("poses.csv").substr(0, 32), "pose,scan,q1_deg,q2_deg,q3_deg\np");
  auto again = ReadDataset(dir_.string());
  ASSERT_TRUE(again.ok()) << again.status();
  ASSERT_EQ(again->poses.size(), 2u);
  for (size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(again->poses[i].pose_id, ds.poses[i].pose_id);
    EXPECT_EQ(again->poses[i].joints_deg, ds.poses[i].joints_deg);
    EXPECT_TRUE(again->poses[i].scan_file.empty());
    EXPECT_FALSE(again->poses[i].apex_mm.has_value());
  }
  EXPECT_FALSE(WritePosesCsv((dir_ / "empty.csv").string(), Dataset{}).ok());
}

TEST_F(DatasetTest, WriterRoundTripsDoublesExactlyAndRejectsBadPoses) {
  Dataset ds;
  ds.poses.push_back({3, "", {0.1, 1.0 / 3.0}, Eigen::Vector3d(1e-300, -2.5, 700.0 / 7.0), {}});
  ds.poses.push_back({4, "", {-179.99999999999997, 2e-17}, std::nullopt, {}});
  ASSERT_TRUE(WriteDataset(dir_.string(), ds).ok());
  auto back = ReadDataset(dir_.string());
  ASSERT_TRUE(back.ok()) << back.status();
  EXPECT_EQ(back->poses[0].joints_deg, ds.poses[0].joints_deg);
  EXPECT_EQ(*back->poses[0].apex_mm, *ds.poses[0].apex_mm);
  EXPECT_EQ(back->poses[1].joints_deg, ds.poses[1].joints_deg);
  EXPECT_FALSE(back->poses[1].apex_mm.has_value());

  Dataset bad = ds;
  bad.poses[1].pose_id = 3;
  EXPECT_NE(WriteDataset(dir_.string(), bad).message().find("duplicate pose id 3"),
            std::string::npos);
  bad = ds;
  bad.poses[0].pose_id = -1;
  EXPECT_EQ(WriteDataset(dir_.string(), bad).code(), absl::StatusCode::kInvalidArgument);
  bad = ds;
  bad.poses[1].joints_deg.pop_back();
  EXPECT_NE(WriteDataset(dir_.string(), bad).message().find("has 1 joints"), std::string::npos);
  bad = ds;
  bad.poses[0].scan_file = "a,b.ply";
  EXPECT_EQ(WriteDataset(dir_.string(), bad).code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(WriteDataset(dir_.string(), Dataset{}).code(), absl::StatusCode::kInvalidArgument);
}

TEST_F(DatasetTest, CaptureSourcesPickScanOrApex) {
  Write("scans/p001.xyz", "0 0 0\n");
  Write("scans/p002.xyz", "0 0 0\n");
  Write("poses.csv", "pose,scan,q1_deg\np001,scans/p001.xyz,1\np002,scans/p002.xyz,2\np003,,3\n");
  Write("points.csv", "pose,x_mm,y_mm,z_mm\np002,4,5,6\np003,7,8,9\n");
  for (bool prefer_points : {false, true}) {
    auto c = ReadCaptureSources(dir_.string(), prefer_points);
    ASSERT_TRUE(c.ok()) << c.status();
    ASSERT_EQ(c->size(), 3u);
    EXPECT_EQ((*c)[0].pose_id, 1);
    EXPECT_EQ((*c)[0].scan_path, (dir_ / "scans/p001.xyz").string());
    EXPECT_FALSE((*c)[0].apex_mm.has_value());
    EXPECT_EQ((*c)[1].joints_deg, (std::vector<double>{2}));
    if (prefer_points) {
      EXPECT_TRUE((*c)[1].scan_path.empty());
      EXPECT_EQ(*(*c)[1].apex_mm, Eigen::Vector3d(4, 5, 6));
    } else {
      EXPECT_EQ((*c)[1].scan_path, (dir_ / "scans/p002.xyz").string());
      EXPECT_FALSE((*c)[1].apex_mm.has_value());
    }
    EXPECT_TRUE((*c)[2].scan_path.empty());
    EXPECT_EQ(*(*c)[2].apex_mm, Eigen::Vector3d(7, 8, 9));
  }
  Write("poses.csv", "pose,scan,q1_deg\np001,,1\n");
  fs::remove(dir_ / "points.csv");
  const absl::Status s = ReadCaptureSources(dir_.string()).status();
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find("pose 1 has neither a scan file"), std::string::npos) << s;
}

TEST_F(DatasetTest, ErrorsNameFileAndLine) {
  EXPECT_EQ(ReadDataset((dir_ / "missing").string()).status().code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(ReadStatus().code(), absl::StatusCode::kNotFound);  // neither file

  struct Case {
    const char* poses;   // poses.csv ("" : none)
    const char* points;  // points.csv ("" : none)
    const char* error;   // in the InvalidArgument message
  };
  const char* const kPose1 = "pose,scan,q1_deg\np1,,1\n";
  const Case kCases[] = {
      {"pose,scan,q1_deg,q3_deg\n", "", "expected 'q2_deg'"},
      {"pose,scan,q1_deg\np1,,1\np2,,abc\n", "", "line 3, column q1_deg: 'abc'"},
      {"pose,scan,q1_deg\np1,,1\np1,,2\n", "", "line 3: duplicate pose 'p1'"},
      {"pose,scan,q1_deg\n,,1\n", "", "line 2: empty pose id"},
      {"pose,scan,q1_deg\np1,,1,5\n", "", "line 2: 4 fields"},
      {"pose,scan,q1_deg\np1,../etc/passwd,1\n", "", "relative"},
      {"pose,scan,q1_deg\np1,scans/nope.ply,1\n", "", "does not exist"},
      {kPose1, "pose,x_mm,y_mm,z_mm,q1_deg\np1,0,0,0,2\n", "differs from poses.csv"},
      {kPose1, "pose,x_mm,y_mm,z_mm\np9,0,0,0\n", "no joint values"},
      {kPose1, "pose,x,y,z\n", "pose,x_mm,y_mm,z_mm"},
      {kPose1, "pose,x_mm,y_mm,z_mm\np1,0,nan,0\n", "not a finite number"},
      {kPose1, "pose,x_mm,y_mm,z_mm,q1_deg,q2_deg\np1,0,0,0,1,2\n",
       "has 2 joint columns, poses.csv has 1"},
  };
  for (const Case& c : kCases) {
    fs::remove(dir_ / "poses.csv");
    fs::remove(dir_ / "points.csv");
    if (*c.poses) Write("poses.csv", c.poses);
    if (*c.points) Write("points.csv", c.points);
    const absl::Status s = ReadStatus();
    EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument) << c.error << ": " << s;
    EXPECT_NE(s.message().find(c.error), std::string::npos) << s;
  }
}

}  // namespace
}  // namespace calib::dataset
