#include "calib/base/grpc_status.h"

#include <gtest/gtest.h>

namespace calib::base {
namespace {

TEST(GrpcStatus, EveryCodeRoundTripsWithItsMessage) {
  for (int c = 0; c <= 16; ++c) {
    const auto code = static_cast<absl::StatusCode>(c);
    const absl::Status s(code, c == 0 ? "" : "why");
    const grpc::Status g = ToGrpcStatus(s);
    EXPECT_EQ(static_cast<int>(g.error_code()), c);
    if (c != 0) {
      EXPECT_EQ(g.error_message(), "why");
    }
    EXPECT_EQ(FromGrpcStatus(g), s);
  }
}

TEST(GrpcStatus, ALongMessageIsCutSoItsTrailerStaysUnderAClientsMetadataLimit) {
  const std::string long_message = std::string(10, 'a') + std::string(9000, '\n');
  const grpc::Status g = ToGrpcStatus(absl::NotFoundError(long_message));
  EXPECT_EQ(g.error_code(), grpc::StatusCode::NOT_FOUND);
  EXPECT_LE(g.error_message().size(), kMaxGrpcMessageBytes + 40);
  EXPECT_EQ(g.error_message().substr(0, kMaxGrpcMessageBytes),
            long_message.substr(0, kMaxGrpcMessageBytes));
  EXPECT_NE(g.error_message().find("(message cut, 9010 bytes)"), std::string::npos);
  // At the limit: unchanged.
  const std::string fits(kMaxGrpcMessageBytes, 'b');
  EXPECT_EQ(ToGrpcStatus(absl::InternalError(fits)).error_message(), fits);
}

TEST(GrpcStatus, CodeNamesAreTheCanonicalOnes) {
  EXPECT_EQ(GrpcCodeName(grpc::StatusCode::OK), "OK");
  EXPECT_EQ(GrpcCodeName(grpc::StatusCode::INVALID_ARGUMENT), "INVALID_ARGUMENT");
  EXPECT_EQ(GrpcCodeName(grpc::StatusCode::RESOURCE_EXHAUSTED), "RESOURCE_EXHAUSTED");
  EXPECT_EQ(GrpcCodeName(grpc::StatusCode::UNAUTHENTICATED), "UNAUTHENTICATED");
}

}  // namespace
}  // namespace calib::base
