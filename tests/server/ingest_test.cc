// The ingest core (server/ingest/ingest.h) without a server: uploads as their stream
// messages, a real SQLite store in a per-test temporary directory, and a counting apex
// estimator (the real one, or a stub where the estimate does not matter).
#include "server/ingest/ingest.h"

#include <atomic>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "calib/storage/store.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "test_util.h"

namespace calib::server {
namespace {

using ::testing::HasSubstr;
namespace v1 = ::calib::v1;

class IngestTest : public testutil::TestWithTempDir {
 protected:
  void SetUp() override {
    store_ = testutil::OpenStore(TempPath("calib.db"));
    ASSERT_NE(store_, nullptr);
    session_ = testutil::CreateRb5Session(*store_);
    ASSERT_FALSE(session_.empty());
    ctx_.store = store_.get();
    ctx_.config.max_scan_points = 200'000;
    ctx_.estimate_apex = [this](const cloud::PointCloud& cloud,
                                const feature::ApexOptions& options) {
      ++estimates_;
      return stub_ ? stub_(cloud, options) : feature::EstimateApex(cloud, options);
    };
  }

  v1::UploadCaptureRequest Header(int pose, int64_t points, int joints = 6) const {
    return testutil::UploadHeader(session_, pose, points, joints);
  }

  // The header, then `payload` cut into `chunk_bytes` pieces.
  std::vector<v1::UploadCaptureRequest> Messages(const v1::UploadCaptureRequest& header,
                                                 const std::string& payload,
                                                 size_t chunk_bytes = 65536) const {
    std::vector<v1::UploadCaptureRequest> out = {header};
    for (size_t off = 0; off < payload.size(); off += chunk_bytes) {
      out.emplace_back().set_chunk(payload.substr(off, chunk_bytes));
    }
    return out;
  }

  int CaptureCount() {
    absl::StatusOr<storage::Page<storage::CaptureRecord>> page =
        store_->ListCaptures(session_, 1000, "");
    EXPECT_TRUE(page.ok()) << page.status();
    return page.ok() ? static_cast<int>(page->items.size()) : -1;
  }

  v1::AddMeasuredCaptureRequest Measured(int pose) const {
    v1::AddMeasuredCaptureRequest req;
    req.set_session_id(session_);
    req.set_pose_id(pose);
    for (int j = 0; j < 6; ++j) req.add_joints_deg(5.0 * j);
    req.mutable_apex_mm()->set_x(1);
    req.mutable_apex_mm()->set_y(2);
    req.mutable_apex_mm()->set_z(700);
    return req;
  }

  std::unique_ptr<storage::Store> store_;
  std::string session_;
  IngestContext ctx_;
  std::atomic<int> estimates_{0};
  ApexEstimator stub_;  // empty: the real estimator
};

// A stub estimator that never finds a jig: the scan is stored REJECTED.
absl::StatusOr<feature::ApexResult> NoJig(const cloud::PointCloud&, const feature::ApexOptions&) {
  return absl::NotFoundError("no jig (stub)");
}

TEST_F(IngestTest, AcceptedScanIsStoredWithItsApexAndItsRawScan) {
  const testutil::Scan scan = testutil::JigScan(Eigen::Vector3d(20, -30, 700), 5);
  // 1000-byte chunks: points straddle chunk boundaries.
  absl::StatusOr<storage::CaptureRecord> c =
      IngestUpload(ctx_, Messages(Header(3, scan.points), scan.bytes, 1000));
  ASSERT_TRUE(c.ok()) << c.status();
  EXPECT_EQ(c->state, storage::CaptureState::kAccepted) << c->rejection_reason;
  EXPECT_EQ(c->source, storage::CaptureSource::kScan);
  EXPECT_EQ(c->point_count, scan.points);
  EXPECT_EQ(estimates_, 1);
  // Simulator truth, not the estimator's own output.
  const Eigen::Vector3d apex(c->apex_mm[0], c->apex_mm[1], c->apex_mm[2]);
  EXPECT_LT((apex - scan.true_apex_mm).norm(), 0.02);
  v1::FeatureResult feature;
  ASSERT_TRUE(feature.ParseFromString(c->feature_data));
  EXPECT_EQ(feature.faces_size(), 3);
  EXPECT_DOUBLE_EQ(feature.apex_mm().z(), c->apex_mm[2]);
  EXPECT_EQ(c->joints_deg, (std::vector<double>{0, 10, 20, 30, 40, 50}));

  absl::StatusOr<storage::CaptureRecord> got = store_->GetCapture(session_, 3);
  ASSERT_TRUE(got.ok()) << got.status();
  EXPECT_EQ(got->apex_mm[2], c->apex_mm[2]);
  EXPECT_EQ(*store_->GetCaptureScan(session_, 3), scan.bytes);
  EXPECT_EQ(store_->GetSession(session_)->accepted_capture_count, 1);

  // Re-processing the stored scan gives the same apex, bit for bit (same seed, same scan).
  absl::StatusOr<storage::CaptureRecord> again = ReprocessCapture(ctx_, session_, 3);
  ASSERT_TRUE(again.ok()) << again.status();
  EXPECT_EQ(again->apex_mm[0], c->apex_mm[0]);
  EXPECT_EQ(again->apex_mm[2], c->apex_mm[2]);
}

TEST_F(IngestTest, ScanWithoutJigIsStoredRejectedAndCanBeReplaced) {
  const testutil::Scan wall = testutil::JigScan(Eigen::Vector3d(0, 0, 700), 4, /*with_jig=*/false);
  absl::StatusOr<storage::CaptureRecord> c =
      IngestUpload(ctx_, Messages(Header(8, wall.points), wall.bytes));
  ASSERT_TRUE(c.ok()) << c.status();
  EXPECT_EQ(c->state, storage::CaptureState::kRejected);
  EXPECT_FALSE(c->rejection_reason.empty());
  EXPECT_EQ(c->apex_mm[0], 0);
  EXPECT_EQ(*store_->GetCaptureScan(session_, 8), wall.bytes);  // kept for re-processing
  EXPECT_EQ(store_->GetSession(session_)->capture_count, 1);
  EXPECT_EQ(store_->GetSession(session_)->accepted_capture_count, 0);
  // A rejected capture does not block its pose.
  const testutil::Scan good = testutil::JigScan(Eigen::Vector3d(0, 0, 700), 4);
  absl::StatusOr<storage::CaptureRecord> replaced =
      IngestUpload(ctx_, Messages(Header(8, good.points), good.bytes));
  ASSERT_TRUE(replaced.ok()) << replaced.status();
  EXPECT_EQ(replaced->state, storage::CaptureState::kAccepted);
  EXPECT_EQ(CaptureCount(), 1);
}

TEST_F(IngestTest, DuplicatePoseIsRefusedAtTheHeaderBeforeAnyChunkOrEstimate) {
  ASSERT_TRUE(IngestMeasured(ctx_, Measured(3)).ok());
  // The header alone is refused: the client never has to send the scan.
  const v1::UploadCaptureRequest header = Header(3, 20000);
  const absl::Status early = BeginScanUpload(ctx_, &header).status();
  EXPECT_EQ(early.code(), absl::StatusCode::kAlreadyExists) << early;
  EXPECT_THAT(early.message(), HasSubstr("pose_id 3"));
  // A whole upload to the taken pose: refused without estimating the scan.
  const testutil::Scan scan = testutil::JigScan(Eigen::Vector3d(0, 0, 700), 6);
  const absl::Status whole =
      IngestUpload(ctx_, Messages(Header(3, scan.points), scan.bytes)).status();
  EXPECT_EQ(whole.code(), absl::StatusCode::kAlreadyExists) << whole;
  EXPECT_EQ(estimates_, 0) << "the scan was estimated although its pose was taken";
  EXPECT_EQ(CaptureCount(), 1);
  // A measured capture at a taken pose likewise.
  EXPECT_EQ(IngestMeasured(ctx_, Measured(3)).status().code(), absl::StatusCode::kAlreadyExists);
}

TEST_F(IngestTest, BadHeadersAreRefusedBeforeAnyChunk) {
  struct Case {
    const char* name;
    v1::UploadCaptureRequest first;
    absl::StatusCode code;
    const char* message;
  };
  std::vector<Case> cases;
  cases.push_back({"no header", {}, absl::StatusCode::kInvalidArgument, "first message"});
  cases.back().first.set_chunk("abc");
  cases.push_back({"unknown session", Header(1, 100), absl::StatusCode::kNotFound, "s-999"});
  cases.back().first.mutable_header()->set_session_id("s-999");
  cases.push_back(
      {"no session id", Header(1, 100), absl::StatusCode::kInvalidArgument, "session_id is empty"});
  cases.back().first.mutable_header()->clear_session_id();
  cases.push_back(
      {"joint count", Header(1, 100, 5), absl::StatusCode::kInvalidArgument, "has 6 joints"});
  cases.push_back({"NaN joint", Header(1, 100), absl::StatusCode::kInvalidArgument, "not finite"});
  cases.back().first.mutable_header()->set_joints_deg(2, std::nan(""));
  cases.push_back(
      {"radians? no: counts", Header(1, 100), absl::StatusCode::kInvalidArgument, "|q| > 720"});
  cases.back().first.mutable_header()->set_joints_deg(4, 4096);
  cases.push_back({"point format", Header(1, 100), absl::StatusCode::kInvalidArgument,
                   "POINT_FORMAT_XYZ_F32_LE"});
  cases.back().first.mutable_header()->set_point_format(v1::POINT_FORMAT_UNSPECIFIED);
  cases.push_back({"empty scan", Header(1, 0), absl::StatusCode::kInvalidArgument, "empty"});
  cases.push_back({"too many points", Header(1, 200'001), absl::StatusCode::kResourceExhausted,
                   "max_scan_points 200000"});
  cases.push_back(
      {"negative pose", Header(-2, 100), absl::StatusCode::kInvalidArgument, "negative"});
  for (const Case& c : cases) {
    const absl::Status s = BeginScanUpload(ctx_, &c.first).status();
    EXPECT_EQ(s.code(), c.code) << c.name << ": " << s;
    EXPECT_THAT(s.message(), HasSubstr(c.message)) << c.name;
  }
  const absl::Status empty = BeginScanUpload(ctx_, nullptr).status();
  EXPECT_EQ(empty.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(empty.message(), HasSubstr("stream is empty"));
  EXPECT_EQ(IngestUpload(ctx_, {}).status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(estimates_, 0);
  EXPECT_EQ(CaptureCount(), 0);
}

TEST_F(IngestTest, BadScansStoreNothing) {
  const testutil::Scan scan = testutil::JigScan(Eigen::Vector3d(0, 0, 650), 9);
  std::string nan_payload = scan.bytes;
  const float nan = std::nanf("");
  std::memcpy(nan_payload.data() + 12 * 17 + 4, &nan, 4);
  EXPECT_THAT(IngestUpload(ctx_, Messages(Header(1, scan.points), nan_payload)).status().message(),
              HasSubstr("point 17"));
  EXPECT_THAT(
      IngestUpload(ctx_, Messages(Header(1, scan.points + 1), scan.bytes)).status().message(),
      HasSubstr("point count mismatch"));
  // An estimator failure that is not "no jig" is an error, and nothing is stored.
  stub_ = [](const cloud::PointCloud&,
             const feature::ApexOptions&) -> absl::StatusOr<feature::ApexResult> {
    return absl::InternalError("estimator bug");
  };
  EXPECT_EQ(IngestUpload(ctx_, Messages(Header(1, scan.points), scan.bytes)).status(),
            absl::InternalError("estimator bug"));
  stub_ = [](const cloud::PointCloud&,
             const feature::ApexOptions&) -> absl::StatusOr<feature::ApexResult> {
    return absl::InvalidArgumentError("bad cloud");
  };
  EXPECT_EQ(IngestUpload(ctx_, Messages(Header(1, scan.points), scan.bytes)).status(),
            absl::InvalidArgumentError("bad cloud; nothing was stored"));
  EXPECT_EQ(CaptureCount(), 0);
}

TEST_F(IngestTest, LimitsAreInclusive) {
  ctx_.config.max_scan_points = 100;
  ctx_.config.max_chunk_bytes = 600;
  stub_ = NoJig;
  const std::string points(100 * 12, '\0');  // 100 points at the origin
  // max_scan_points: 100 points are taken (in two chunks at the chunk limit), 101 are not.
  absl::StatusOr<storage::CaptureRecord> at =
      IngestUpload(ctx_, Messages(Header(0, 100), points, 600));
  ASSERT_TRUE(at.ok()) << at.status();
  EXPECT_EQ(at->point_count, 100);
  EXPECT_EQ(at->state, storage::CaptureState::kRejected);
  EXPECT_EQ(at->rejection_reason, "no jig (stub)");
  const v1::UploadCaptureRequest over = Header(1, 101);
  EXPECT_EQ(BeginScanUpload(ctx_, &over).status().code(), absl::StatusCode::kResourceExhausted);
  // max_chunk_bytes: a chunk of 601 bytes is refused.
  const absl::Status big = IngestUpload(ctx_, Messages(Header(2, 100), points, 601)).status();
  EXPECT_EQ(big.code(), absl::StatusCode::kResourceExhausted) << big;
  EXPECT_THAT(big.message(), HasSubstr("chunk 1 has 601 bytes"));
  EXPECT_EQ(estimates_, 1);
  EXPECT_EQ(CaptureCount(), 1);
}

TEST_F(IngestTest, MeasuredCaptures) {
  absl::StatusOr<storage::CaptureRecord> c = IngestMeasured(ctx_, Measured(0));
  ASSERT_TRUE(c.ok()) << c.status();
  EXPECT_EQ(c->source, storage::CaptureSource::kMeasured);
  EXPECT_EQ(c->state, storage::CaptureState::kAccepted);
  EXPECT_EQ(c->apex_mm[2], 700);
  v1::AddMeasuredCaptureRequest missing = Measured(1);
  missing.clear_apex_mm();
  EXPECT_THAT(IngestMeasured(ctx_, missing).status().message(), HasSubstr("apex_mm is missing"));
  v1::AddMeasuredCaptureRequest far = Measured(1);
  far.mutable_apex_mm()->set_y(100'001);
  EXPECT_THAT(IngestMeasured(ctx_, far).status().message(), HasSubstr("component 1"));
  // Markers 1 to 16 (CalibrationOptions::kMaxExtraMarkers), each once, with a position.
  auto with_marker = [&](int pose, int marker) {
    v1::AddMeasuredCaptureRequest req = Measured(pose);
    v1::MarkerPoint* m = req.add_markers();
    m->set_marker(marker);
    m->mutable_position_mm()->set_z(650);
    return req;
  };
  absl::StatusOr<storage::CaptureRecord> last = IngestMeasured(ctx_, with_marker(2, 16));
  ASSERT_TRUE(last.ok()) << last.status();
  ASSERT_EQ(last->markers.size(), 1u);
  EXPECT_EQ(last->markers[0].marker, 16);
  EXPECT_THAT(IngestMeasured(ctx_, with_marker(3, 17)).status().message(),
              HasSubstr("markers[0].marker = 17 is not in [1, 16]"));
  EXPECT_THAT(IngestMeasured(ctx_, with_marker(3, 0)).status().message(),
              HasSubstr("marker 0 is apex_mm"));
  v1::AddMeasuredCaptureRequest twice = with_marker(3, 4);
  *twice.add_markers() = twice.markers(0);
  EXPECT_THAT(IngestMeasured(ctx_, twice).status().message(), HasSubstr("marker 4 is given twice"));
  // A measured capture has no scan to re-process.
  EXPECT_EQ(ReprocessCapture(ctx_, session_, 0).status().code(),
            absl::StatusCode::kFailedPrecondition);
  EXPECT_EQ(estimates_, 0);
  EXPECT_EQ(CaptureCount(), 2);  // poses 0 and 2: the refused ones stored nothing
}

}  // namespace
}  // namespace calib::server
