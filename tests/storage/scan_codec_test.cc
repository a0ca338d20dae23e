#include "calib/storage/scan_codec.h"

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
