// Several markers per pose through a real calibd (separate processes): calibctl simulate
// --markers writes points.csv with a marker column, calibctl upload sends each pose's
// markers with its apex (AddMeasuredCapture), and calibctl calibrate --marker-offset-mm
// identifies the markers' offsets with the arm. Truth is the simulator's (noise-free
// points: the held-out distances of every marker are reproduced); and the error paths.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "absl/strings/ascii.h"
#include "calib/client/client.h"
#include "calibd_client_test.h"
#include "nlohmann/json.hpp"
#include "process_test.h"

namespace calib {
namespace {

class MarkersIntegrationTest : public CalibdClientTest {
 protected:
  // Simulates an ideal cell with 2 bracket markers, noise-free, and uploads it.
  std::string SimulateAndUpload(const std::string& name) {
    const std::string dir = root_.path() + "/" + name;
    RunResult sim = Calibctl({"simulate", dir, "--ideal", "--no-scans", "--markers", "2",
                              "--apex-noise-mm", "0", "--poses", "40", "--seed", "4"});
    EXPECT_EQ(sim.exit_code, 0) << sim.err;
    RunResult up = Calibctl({"upload", dir, "--robot", "rb5-850", "-j", "2"});
    EXPECT_EQ(up.exit_code, 0) << up.err;
    return std::string(absl::StripAsciiWhitespace(up.out));
  }
};

TEST_F(MarkersIntegrationTest, UploadedMarkersAreIdentifiedWithTheArm) {
  const std::string session = SimulateAndUpload("cell");
  // Every capture carries its 2 markers.
  absl::StatusOr<std::vector<v1::Capture>> captures = client_->ListCaptures(session);
  ASSERT_TRUE(captures.ok()) << captures.status();
  ASSERT_EQ(captures->size(), 40u);
  for (const v1::Capture& c : *captures) {
    ASSERT_EQ(c.markers_size(), 2) << c.pose_id();
    EXPECT_EQ(c.markers(0).marker(), 1);
    EXPECT_EQ(c.markers(1).marker(), 2);
  }
  RunResult get = Calibctl({"captures", "get", "-s", session, "--pose", "1"});
  EXPECT_EQ(get.exit_code, 0) << get.err;
  EXPECT_NE(get.out.find("marker 2 position_mm "), std::string::npos) << get.out;
  for (const char* model : {"distance", "position"}) {
    SCOPED_TRACE(model);
    RunResult cal = Calibctl({"calibrate", "-s", session, "--model", model, "--marker-offset-mm",
                              "60,0,40", "--marker-offset-mm", "-30,50,70", "--wait", "--json"});
    ASSERT_EQ(cal.exit_code, 0) << cal.err;
    const nlohmann::json r = nlohmann::json::parse(cal.out)["result"];
    // Held-out distances between all points (tool point and markers) of the true arm.
    EXPECT_LT(r["stats"]["test_after"]["rms_mm"].get<double>(), 1e-4);
    EXPECT_GT(r["stats"]["test_before"]["rms_mm"].get<double>(), 0.1);
    int markers = 0, identified = 0;
    for (const auto& p : r["parameters"]) {
      const std::string name = p["name"];
      if (name.rfind("marker", 0) != 0) continue;
      ++markers;
      identified += p.value("identified", false) ? 1 : 0;
      EXPECT_EQ(p["unit"], "mm");
    }
    EXPECT_EQ(markers, 6);
    EXPECT_GE(identified, 4);
  }

  // Markers are measured points: with rendered scans they are refused.
  RunResult scans = Calibctl({"simulate", root_.path() + "/scans", "--markers", "1"});
  EXPECT_NE(scans.exit_code, 0);
  EXPECT_NE(scans.err.find("--markers needs --no-scans"), std::string::npos) << scans.err;
  // The same session without the offsets: the markers are refused, naming what to give.
  RunResult none = Calibctl({"calibrate", "-s", session, "--wait", "--json"});
  EXPECT_NE(none.exit_code, 0);
  EXPECT_NE((none.out + none.err).find("no marker offsets were given"), std::string::npos)
      << none.out << none.err;
  // Flags that are not x,y,z: exit 2-style failure before anything is submitted.
  RunResult bad = Calibctl({"calibrate", "-s", session, "--marker-offset-mm", "1,2"});
  EXPECT_NE(bad.exit_code, 0);
  EXPECT_NE(bad.err.find("--marker-offset-mm has 2 values"), std::string::npos) << bad.err;
}

TEST_F(MarkersIntegrationTest, BadMarkersAreInvalidArgumentAndStoreNothing) {
  absl::StatusOr<v1::Session> session = client_->CreateSession("rb5-850");
  ASSERT_TRUE(session.ok()) << session.status();
  const std::vector<double> q = {0, 10, 80, 0, -90, 0};
  auto add = [&](std::vector<v1::MarkerPoint> markers) {
    return client_->AddMeasuredCapture(session->session_id(), 1, q, 1, 2, 700, markers);
  };
  v1::MarkerPoint m;
  m.set_marker(0);
  m.mutable_position_mm()->set_z(700);
  absl::StatusOr<v1::Capture> r = add({m});
  EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(r.status().message().find("is not in [1, 16]"), std::string::npos) << r.status();
  m.set_marker(1);
  r = add({m, m});
  EXPECT_NE(r.status().message().find("marker 1 is given twice"), std::string::npos);
  v1::MarkerPoint far = m;
  far.mutable_position_mm()->set_x(1e9);
  r = add({far});
  EXPECT_NE(r.status().message().find("markers[0].position_mm component 0"), std::string::npos);
  v1::MarkerPoint missing;
  missing.set_marker(2);
  r = add({missing});
  EXPECT_NE(r.status().message().find("markers[0].position_mm is missing"), std::string::npos);
  EXPECT_TRUE(client_->ListCaptures(session->session_id())->empty());
  r = add({m});
  ASSERT_TRUE(r.ok()) << r.status();
  ASSERT_EQ(r->markers_size(), 1);
  EXPECT_EQ(r->markers(0).position_mm().z(), 700);
}

}  // namespace
}  // namespace calib
