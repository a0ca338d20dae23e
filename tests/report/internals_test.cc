// The report's internals: per-pose errors against the closed form of the hand-made
// fixture, escaping, the dataset fingerprint.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <string>

#include "fixture.h"
#include "html.h"
#include "pose_errors.h"
#include "sections.h"

namespace calib::report::internal {
namespace {

using ::testing::HasSubstr;

TEST(ComputePoseErrors, MatchesTheClosedForm) {
  const testing::JobData d = testing::HandMadeJob();
  absl::StatusOr<PoseErrors> e = ComputePoseErrors(d.job.result(), d.Input().captures);
  ASSERT_TRUE(e.ok()) << e.status();
  EXPECT_EQ(e->reference_pose_id, 0);
  ASSERT_EQ(e->poses.size(), 6u);
  for (const PoseError& p : e->poses) {
    // Measured distances come from a = 101 mm, the models have 100 and 100.5 mm.
    EXPECT_NEAR(p.before_mm, 1.0 * testing::HandMadeChord(p.pose_id), 1e-9) << p.pose_id;
    EXPECT_NEAR(p.after_mm, 0.5 * testing::HandMadeChord(p.pose_id), 1e-9) << p.pose_id;
    EXPECT_EQ(p.test, p.pose_id >= 5) << p.pose_id;
  }
  EXPECT_TRUE(e->warnings.empty()) << e->warnings.front();
}

TEST(ComputePoseErrors, WarnsWhenTheResultDoesNotMatchTheCaptures) {
  testing::JobData d = testing::HandMadeJob();
  d.captures[5].mutable_apex_mm()->set_z(700.5);  // moved after the job ran
  absl::StatusOr<PoseErrors> e = ComputePoseErrors(d.job.result(), d.Input().captures);
  ASSERT_TRUE(e.ok()) << e.status();
  ASSERT_EQ(e->warnings.size(), 1u);
  EXPECT_THAT(e->warnings[0], HasSubstr("held-out"));
}

TEST(ComputePoseErrors, NeedsTheReferenceCapture) {
  testing::JobData d = testing::HandMadeJob();
  d.captures[0].set_state(calib::v1::CAPTURE_STATE_REJECTED);
  EXPECT_EQ(ComputePoseErrors(d.job.result(), d.Input().captures).status().code(),
            absl::StatusCode::kFailedPrecondition);
  d = testing::HandMadeJob();
  d.job.mutable_result()->set_nominal_model_text("links: [");
  EXPECT_THAT(ComputePoseErrors(d.job.result(), d.Input().captures).status().message(),
              HasSubstr("nominal model text"));
}

TEST(Html, EscapesTextAndScriptJson) {
  EXPECT_EQ(Escape("<a href=\"x\">'&'</a>"),
            "&lt;a href=&quot;x&quot;&gt;&#39;&amp;&#39;&lt;/a&gt;");
  EXPECT_EQ(JsonForScript({{"s", "</script><!--&"}}),
            "{\"s\":\"\\u003c/script\\u003e\\u003c!--\\u0026\"}");
  EXPECT_EQ(JsonForScript(std::string("\xff")), "\"\xef\xbf\xbd\"");  // invalid UTF-8
  EXPECT_EQ(Num(std::numeric_limits<double>::infinity()), "n/a");
  EXPECT_EQ(EnumLabel("METHOD_LEVENBERG_MARQUARDT", "METHOD_", "default"), "levenberg marquardt");
  EXPECT_EQ(EnumLabel("METHOD_UNSPECIFIED", "METHOD_", "default"), "default");
}

TEST(DatasetFingerprint, OrderFreeAndSensitiveToTheData) {
  testing::JobData d = testing::HandMadeJob();
  std::vector<const calib::v1::Capture*> c = d.Input().captures;
  const std::string f = DatasetFingerprint(c);
  EXPECT_THAT(f, ::testing::MatchesRegex("fnv1a64:[0-9a-f]{16}"));
  std::swap(c[0], c[3]);
  EXPECT_EQ(DatasetFingerprint(c), f);
  d.captures[2].mutable_apex_mm()->set_x(d.captures[2].apex_mm().x() + 1e-9);
  EXPECT_NE(DatasetFingerprint(c), f);
}

}  // namespace
}  // namespace calib::report::internal
