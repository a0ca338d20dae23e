// UploadAssembler (server/ingest/upload_assembler.h): an upload's header and chunks as
// plain data, without a server or a store.
#include "server/ingest/upload_assembler.h"

#include <cmath>
#include <cstring>
#include <string>
#include <utility>
#include <vector>

#include "gmock/gmock.h"
#include "gtest/gtest.h"

namespace calib::server {
namespace {

using ::testing::HasSubstr;
namespace v1 = ::calib::v1;

v1::UploadCaptureHeader Header(int64_t points) {
  v1::UploadCaptureHeader h;
  h.set_point_format(v1::POINT_FORMAT_XYZ_F32_LE);
  h.set_point_count(points);
  return h;
}

// n points with distinct coordinates: point i = (i, -2 i, 0.5 i + 700) mm.
std::vector<float> Points(int64_t n) {
  std::vector<float> xyz;
  for (int64_t i = 0; i < n; ++i) {
    xyz.push_back(static_cast<float>(i));
    xyz.push_back(static_cast<float>(-2 * i));
    xyz.push_back(static_cast<float>(0.5 * static_cast<double>(i) + 700));
  }
  return xyz;
}

std::string Bytes(const std::vector<float>& xyz) {
  return std::string(reinterpret_cast<const char*>(xyz.data()), xyz.size() * sizeof(float));
}

constexpr UploadLimits kLimits{.max_scan_points = 1000, .max_chunk_bytes = 1200};

TEST(UploadAssembler, ChunksThatCutPointsGiveThePointsBack) {
  const std::vector<float> xyz = Points(500);
  const std::string bytes = Bytes(xyz);
  for (size_t chunk : {size_t{1}, size_t{5}, size_t{12}, size_t{1000}, size_t{1200}}) {
    absl::StatusOr<UploadAssembler> a = UploadAssembler::Create(Header(500), kLimits);
    ASSERT_TRUE(a.ok()) << a.status();
    for (size_t off = 0; off < bytes.size(); off += chunk) {
      ASSERT_TRUE(a->AddChunk(absl::string_view(bytes).substr(off, chunk)).ok()) << chunk;
    }
    EXPECT_EQ(a->bytes_received(), 6000);
    EXPECT_EQ(a->chunks_received(), static_cast<int64_t>((bytes.size() + chunk - 1) / chunk));
    absl::StatusOr<PackedPoints> p = std::move(*a).Finish();
    ASSERT_TRUE(p.ok()) << p.status();
    EXPECT_EQ(p->point_count, 500);
    ASSERT_EQ(p->cloud.size(), 500u);
    for (size_t i = 0; i < 500; ++i) {
      ASSERT_EQ(p->cloud.points[i], Eigen::Vector3f(xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]))
          << "chunk " << chunk << " point " << i;
    }
    EXPECT_EQ(p->bytes(), bytes);
  }
}

TEST(UploadAssembler, HeaderChecks) {
  EXPECT_TRUE(UploadAssembler::Create(Header(1), kLimits).ok());
  v1::UploadCaptureHeader format = Header(10);
  format.set_point_format(v1::POINT_FORMAT_UNSPECIFIED);
  absl::Status s = UploadAssembler::Create(format, kLimits).status();
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(s.message(), HasSubstr("POINT_FORMAT_XYZ_F32_LE"));
  for (int64_t n : {0, -5}) {
    s = UploadAssembler::Create(Header(n), kLimits).status();
    EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument) << n;
    EXPECT_THAT(s.message(), HasSubstr("empty"));
  }
}

TEST(UploadAssembler, MaxScanPointsIsInclusive) {
  EXPECT_TRUE(UploadAssembler::Create(Header(1000), kLimits).ok());
  const absl::Status over = UploadAssembler::Create(Header(1001), kLimits).status();
  EXPECT_EQ(over.code(), absl::StatusCode::kResourceExhausted);
  EXPECT_THAT(over.message(),
              HasSubstr("point_count 1001 exceeds the server's max_scan_points 1000"));
}

TEST(UploadAssembler, MaxChunkBytesIsInclusive) {
  const std::string bytes = Bytes(Points(300));  // 3600 bytes
  absl::StatusOr<UploadAssembler> a = UploadAssembler::Create(Header(300), kLimits);
  ASSERT_TRUE(a.ok());
  EXPECT_TRUE(a->AddChunk(bytes.substr(0, 1200)).ok());
  const absl::Status over = a->AddChunk(bytes.substr(1200, 1201));
  EXPECT_EQ(over.code(), absl::StatusCode::kResourceExhausted);
  EXPECT_THAT(over.message(), HasSubstr("chunk 2 has 1201 bytes"));
}

TEST(UploadAssembler, SizeMismatches) {
  const std::string bytes = Bytes(Points(10));
  {
    absl::StatusOr<UploadAssembler> a = UploadAssembler::Create(Header(9), kLimits);
    ASSERT_TRUE(a.ok());
    EXPECT_TRUE(a->AddChunk(bytes.substr(0, 108)).ok());  // exactly 9 points
    const absl::Status more = a->AddChunk(bytes.substr(108, 1));
    EXPECT_EQ(more.code(), absl::StatusCode::kInvalidArgument);
    EXPECT_THAT(more.message(), HasSubstr("point count mismatch"));
    EXPECT_THAT(more.message(), HasSubstr("at least 109 bytes"));
  }
  {
    absl::StatusOr<UploadAssembler> a = UploadAssembler::Create(Header(10), kLimits);
    ASSERT_TRUE(a.ok());
    EXPECT_TRUE(a->AddChunk(bytes.substr(0, 119)).ok());
    const absl::Status fewer = std::move(*a).Finish().status();
    EXPECT_EQ(fewer.code(), absl::StatusCode::kInvalidArgument);
    EXPECT_THAT(fewer.message(), HasSubstr("carried 119 bytes"));
  }
}

TEST(UploadAssembler, NonFinitePointsAreCountedWithTheFirstIndex) {
  std::vector<float> xyz = Points(50);
  xyz[3 * 17 + 1] = std::nanf("");
  xyz[3 * 40 + 2] = INFINITY;
  absl::StatusOr<UploadAssembler> a = UploadAssembler::Create(Header(50), kLimits);
  ASSERT_TRUE(a.ok());
  ASSERT_TRUE(a->AddChunk(Bytes(xyz)).ok());
  const absl::Status s = std::move(*a).Finish().status();
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(s.message(), HasSubstr("2 non-finite (NaN/Inf) points, the first is point 17"));
}

TEST(UploadAssembler, ASecondHeaderIsRefused) {
  absl::StatusOr<UploadAssembler> a = UploadAssembler::Create(Header(10), kLimits);
  ASSERT_TRUE(a.ok());
  v1::UploadCaptureRequest chunk;
  chunk.set_chunk(Bytes(Points(1)));
  EXPECT_TRUE(a->Add(chunk).ok());
  v1::UploadCaptureRequest header;
  *header.mutable_header() = Header(10);
  const absl::Status s = a->Add(header);
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(s.message(), HasSubstr("message 2 is a second header"));
}

}  // namespace
}  // namespace calib::server
