#include "calib/storage/scan_codec.h"

#include <zlib.h>
#include <zstd.h>

#include <algorithm>
#include <cstdint>
#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "gtest/gtest.h"
#include "storage_test_util.h"

namespace calib::storage {
namespace {

using testutil::SyntheticScan;

// The byte planes of `floats` floats at `src` (plane p = byte p of every float), written
// out plainly: the reference the stored layouts are checked against.
std::string Planes(const std::string& src, size_t first, size_t floats) {
  std::string out;
  for (size_t lane = 0; lane < 4; ++lane) {
    for (size_t i = first; i < first + floats; ++i) out += src[4 * i + lane];
  }
  return out;
}

TEST(ScanCodec, RoundTripsAndCompresses) {
  const std::string raw = SyntheticScan(20000, 7);
  for (int level : {kMinScanCompressionLevel, -1, 0, 1, 5, 9}) {
    absl::StatusOr<EncodedScan> c = EncodeScan(raw, level);
    ASSERT_TRUE(c.ok()) << c.status();
    EXPECT_EQ(c->codec, kScanCodecName);
    EXPECT_EQ(c->raw_size, static_cast<int64_t>(raw.size()));
    EXPECT_LT(c->data.size(), raw.size());  // byte shuffling makes float data compressible
    absl::StatusOr<std::string> back = DecodeScan(*c);
    ASSERT_TRUE(back.ok()) << back.status();
    EXPECT_EQ(*back, raw);
  }
  // A tail that is not a whole float survives, and so does an empty scan.
  for (const std::string& odd : {raw.substr(0, 1001), raw.substr(0, 3), std::string()}) {
    absl::StatusOr<EncodedScan> c = EncodeScan(odd, 1);
    ASSERT_TRUE(c.ok()) << c.status();
    absl::StatusOr<std::string> back = DecodeScan(*c);
    ASSERT_TRUE(back.ok()) << back.status();
    EXPECT_EQ(*back, odd);
  }
}

// The stored format, checked with plain zstd and a shuffle written out here: the frame
// expands to the byte planes of each block of 65536 floats in turn, then the tail. A scan
// of several blocks, the last one short, must not be cut or reordered at block borders.
TEST(ScanCodec, TheFrameIsTheBlockwiseByteShuffleOfTheFloats) {
  const std::string raw = SyntheticScan(70000, 3) + "xyz";  // 210000 floats: 3 blocks + 13392
  absl::StatusOr<EncodedScan> c = EncodeScan(raw, 1);
  ASSERT_TRUE(c.ok()) << c.status();
  std::string expanded(raw.size(), '\0');
  ASSERT_EQ(ZSTD_decompress(expanded.data(), expanded.size(), c->data.data(), c->data.size()),
            raw.size());
  const size_t n = raw.size() / 4;
  std::string expected;
  for (size_t first = 0; first < n; first += 65536) {
    expected += Planes(raw, first, std::min<size_t>(65536, n - first));
  }
  expected += raw.substr(4 * n);
  EXPECT_EQ(expanded, expected);
}

// Scans stored before zstd: one zlib stream of plane 0 of every float, then planes 1, 2,
// 3, then the tail. DecodeScan still reads them.
TEST(ScanCodec, OldZlibScansStillRead) {
  const std::string raw = SyntheticScan(70000, 4) + "ab";
  absl::StatusOr<EncodedScan> c = EncodeScanZlib(raw, 1);
  ASSERT_TRUE(c.ok()) << c.status();
  EXPECT_EQ(c->codec, std::string("shuffle4+zlib"));
  std::string inflated(raw.size(), '\0');
  uLongf size = static_cast<uLongf>(inflated.size());
  ASSERT_EQ(uncompress(reinterpret_cast<Bytef*>(inflated.data()), &size,
                       reinterpret_cast<const Bytef*>(c->data.data()),
                       static_cast<uLong>(c->data.size())),
            Z_OK);
  ASSERT_EQ(size, raw.size());
  const size_t n = raw.size() / 4;
  EXPECT_EQ(inflated, Planes(raw, 0, n) + raw.substr(4 * n));
  absl::StatusOr<std::string> back = DecodeScan(*c);
  ASSERT_TRUE(back.ok()) << back.status();
  EXPECT_EQ(*back, raw);
}

TEST(ScanCodec, CorruptDataIsDataLoss) {
  for (bool zlib : {false, true}) {
    const std::string raw = SyntheticScan(100, 1);
    absl::StatusOr<EncodedScan> c = zlib ? EncodeScanZlib(raw, 1) : EncodeScan(raw, 1);
    ASSERT_TRUE(c.ok());
    EncodedScan flipped = *c;
    flipped.data[flipped.data.size() / 2] ^= 0x5a;  // caught by the frame's checksum
    EXPECT_EQ(DecodeScan(flipped).status().code(), absl::StatusCode::kDataLoss) << zlib;
    EncodedScan cut = *c;
    cut.data.resize(cut.data.size() - 3);
    EXPECT_EQ(DecodeScan(cut).status().code(), absl::StatusCode::kDataLoss) << zlib;
    EncodedScan wrong_size = *c;
    wrong_size.raw_size -= 1;
    EXPECT_EQ(DecodeScan(wrong_size).status().code(), absl::StatusCode::kDataLoss) << zlib;
    wrong_size.raw_size = -1;
    EXPECT_EQ(DecodeScan(wrong_size).status().code(), absl::StatusCode::kDataLoss) << zlib;
    EncodedScan unknown = *c;
    unknown.codec = "lz4";
    absl::Status s = DecodeScan(unknown).status();
    EXPECT_EQ(s.code(), absl::StatusCode::kDataLoss);
    EXPECT_NE(s.message().find("unknown codec 'lz4'"), std::string::npos) << s;
  }
  EXPECT_EQ(EncodeScan("x", kMinScanCompressionLevel - 1).status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(EncodeScan("x", 10).status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(EncodeScanZlib("x", 0).status().code(), absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace calib::storage
