// RunVerification (server/verification.h) without gRPC: the request's model against a
// session's stored captures, and the checks it makes before the library's Verify.
#include "server/verification.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <memory>
#include <string>

#include "calib/kinematics/model_file.h"
#include "calib/kinematics/presets.h"
#include "calib/storage/store.h"
#include "server/robot_registry.h"
#include "support/temp_dir.h"
#include "test_util.h"

namespace calib::server {
namespace {

using ::testing::HasSubstr;
using testutil::CreateRb5Session;
using testutil::OpenStore;

class RunVerificationTest : public ::testing::Test {
 protected:
  void SetUp() override {
    store_ = OpenStore(dir_.File("calib.db"));
    ASSERT_NE(store_, nullptr);
    robots_ = std::make_unique<RobotRegistry>(store_.get());
    session_id_ = CreateRb5Session(*store_, "verify");
    // 12 measured apexes of the virtual cell (true arm = Table 3), noise 0.02 mm.
    ASSERT_NO_FATAL_FAILURE(
        testutil::StoreSimulatedMeasuredCaptures(*store_, session_id_, 12, /*seed=*/5));
  }

  calib::v1::VerifyRequest Request() const {
    calib::v1::VerifyRequest req;
    req.set_session_id(session_id_);
    return req;
  }

  testing::TempDir dir_;
  std::unique_ptr<storage::Store> store_;
  std::unique_ptr<RobotRegistry> robots_;
  std::string session_id_;
};

TEST_F(RunVerificationTest, ARegisteredModelIsVerifiedOnTheSessionsCaptures) {
  calib::v1::VerifyRequest req = Request();
  req.set_robot_model("rb5-850");
  absl::StatusOr<calib::v1::VerifyResponse> r = RunVerification(*store_, *robots_, req);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_EQ(r->session_id(), session_id_);
  EXPECT_EQ(r->report().capture_count(), 12);
  EXPECT_EQ(r->report().pose_count(), 12);
  EXPECT_EQ(r->report().distance_errors().count(), 12 * 11 / 2);
  // The nominal model against the Table 3 arm: errors well above the 0.02 mm noise.
  EXPECT_GT(r->report().distance_errors().rms_mm(), 0.1);
  EXPECT_TRUE(r->passed());  // no thresholds
  EXPECT_FALSE(r->has_nominal());
}

TEST_F(RunVerificationTest, AModelWithAnotherJointCountIsInvalidArgumentNamingBoth) {
  kinematics::RobotModel five = kinematics::Rb5_850();
  five.name = "five-joints";
  five.links.pop_back();
  calib::v1::VerifyRequest req = Request();
  req.set_model_text(kinematics::ModelToYaml(five));
  absl::StatusOr<calib::v1::VerifyResponse> r = RunVerification(*store_, *robots_, req);
  ASSERT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument) << r.status();
  EXPECT_THAT(r.status().message(), HasSubstr("'five-joints' has 5 joints"));
  EXPECT_THAT(r.status().message(), HasSubstr("have 6"));
}

TEST_F(RunVerificationTest, AnUnknownSessionIsNotFound) {
  calib::v1::VerifyRequest req = Request();
  req.set_session_id("s-nope");
  req.set_robot_model("rb5-850");
  EXPECT_EQ(RunVerification(*store_, *robots_, req).status().code(), absl::StatusCode::kNotFound);
}

}  // namespace
}  // namespace calib::server
