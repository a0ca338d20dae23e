#include "calib/storage/scan_codec.h"

#include <zlib.h>

#include <cstdint>
#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "gtest/gtest.h"
#include "storage_test_util.h"

namespace calib::storage {
namespace {

using testutil::SyntheticScan;

TEST(ScanCodec, RoundTripsAndCompresses) {
  const std::string raw = SyntheticScan(20000, 7);
  absl::StatusOr<std::string> c = CompressScan(raw, 1);
  ASSERT_TRUE(c.ok()) << c.status();
  EXPECT_LT(c->size(), raw.size());  // byte shuffling makes float data compressible
  absl::StatusOr<std::string> back = DecompressScan(*c, static_cast<int64_t>(raw.size()));
  ASSERT_TRUE(back.ok()) << back.status();
  EXPECT_EQ(*back, raw);
  // A tail that is not a whole float survives too.
  const std::string odd = raw.substr(0, 1001);
  absl::StatusOr<std::string> c2 = CompressScan(odd, 6);
  ASSERT_TRUE(c2.ok());
  EXPECT_EQ(*DecompressScan(*c2, 1001), odd);
}

// The stored format, checked with plain zlib and a shuffle written out here: the stream
// inflates to byte plane 0 of every float, then plane 1, 2, 3, then the tail. (Scans stored
// before the compressor fed deflate block by block must still read back, and a scan of
// several blocks must not be cut at block borders.)
TEST(ScanCodec, TheStreamIsTheByteShuffleOfTheFloats) {
  const std::string raw = SyntheticScan(70000, 3) + "xyz";  // 210000 floats: 4 blocks a plane
  absl::StatusOr<std::string> c = CompressScan(raw, 1);
  ASSERT_TRUE(c.ok()) << c.status();
  std::string inflated(raw.size(), '\0');
  uLongf size = static_cast<uLongf>(inflated.size());
  ASSERT_EQ(uncompress(reinterpret_cast<Bytef*>(inflated.data()), &size,
                       reinterpret_cast<const Bytef*>(c->data()), static_cast<uLong>(c->size())),
            Z_OK);
  ASSERT_EQ(size, raw.size());
  const size_t n = raw.size() / 4;
  std::string expected;
  for (size_t lane = 0; lane < 4; ++lane) {
    for (size_t i = 0; i < n; ++i) expected += raw[4 * i + lane];
  }
  expected += raw.substr(4 * n);
  EXPECT_EQ(inflated, expected);
}

TEST(ScanCodec, CorruptDataIsDataLoss) {
  absl::StatusOr<std::string> c = CompressScan(SyntheticScan(100, 1), 1);
  ASSERT_TRUE(c.ok());
  std::string bad = *c;
  bad[bad.size() / 2] ^= 0x5a;
  bad.resize(bad.size() - 3);
  EXPECT_EQ(DecompressScan(bad, 1200).status().code(), absl::StatusCode::kDataLoss);
  EXPECT_EQ(DecompressScan(*c, 1199).status().code(), absl::StatusCode::kDataLoss);
  EXPECT_EQ(CompressScan("x", 0).status().code(), absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace calib::storage
