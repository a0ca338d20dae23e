#include "calib/base/status_macros.h"

#include <gtest/gtest.h>

#include <memory>
#include <string>

namespace calib::base {
namespace {

absl::Status FailIf(bool fail) {
  return fail ? absl::InvalidArgumentError("bad") : absl::OkStatus();
}

absl::StatusOr<int> Half(int x) {
  if (x % 2 != 0) return absl::InvalidArgumentError("odd");
  return x / 2;
}

absl::Status Chain(bool fail, int* steps) {
  RETURN_IF_ERROR(FailIf(fail));
  ++*steps;
  return absl::OkStatus();
}

absl::StatusOr<int> Quarter(int x, int* steps) {
  ASSIGN_OR_RETURN(const int h, Half(x));
  ++*steps;
  ASSIGN_OR_RETURN(int q, Half(h));
  ++*steps;
  return q;
}

absl::Status StatusOrThroughReturnIfError(int x) {
  RETURN_IF_ERROR(Half(x));
  return absl::OkStatus();
}

absl::StatusOr<std::unique_ptr<int>> MakeBox(bool fail) {
  if (fail) return absl::NotFoundError("no box");
  return std::make_unique<int>(7);
}

absl::StatusOr<int> Unbox(bool fail) {
  std::unique_ptr<int> box;
  ASSIGN_OR_RETURN(box, MakeBox(fail));  // move-only value into an existing lvalue
  return *box;
}

absl::Status Nested(bool inner_fails) {
  // A RETURN_IF_ERROR inside a lambda inside another one (builds under -Wshadow -Werror).
  RETURN_IF_ERROR([&]() -> absl::Status {
    RETURN_IF_ERROR(FailIf(inner_fails));
    return absl::OkStatus();
  }());
  return absl::OkStatus();
}

TEST(StatusMacros, NestedReturnIfErrorPropagates) {
  EXPECT_TRUE(Nested(false).ok());
  EXPECT_EQ(Nested(true).message(), "bad");
}

TEST(StatusMacros, ReturnIfErrorReturnsTheFailureAndStopsThere) {
  int steps = 0;
  EXPECT_TRUE(Chain(false, &steps).ok());
  EXPECT_EQ(steps, 1);
  const absl::Status s = Chain(true, &steps);
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(s.message(), "bad");
  EXPECT_EQ(steps, 1);
}

TEST(StatusMacros, ReturnIfErrorTakesAStatusOr) {
  EXPECT_TRUE(StatusOrThroughReturnIfError(4).ok());
  EXPECT_EQ(StatusOrThroughReturnIfError(3).message(), "odd");
}

TEST(StatusMacros, AssignOrReturnAssignsOrReturns) {
  int steps = 0;
  absl::StatusOr<int> q = Quarter(12, &steps);
  ASSERT_TRUE(q.ok());
  EXPECT_EQ(*q, 3);
  EXPECT_EQ(steps, 2);
  steps = 0;
  q = Quarter(6, &steps);  // 6 -> 3, then 3 is odd
  EXPECT_EQ(q.status().message(), "odd");
  EXPECT_EQ(steps, 1);
  steps = 0;
  q = Quarter(5, &steps);
  EXPECT_EQ(steps, 0);
}

TEST(StatusMacros, AssignOrReturnMovesMoveOnlyValues) {
  ASSERT_TRUE(Unbox(false).ok());
  EXPECT_EQ(*Unbox(false), 7);
  EXPECT_EQ(Unbox(true).status().code(), absl::StatusCode::kNotFound);
}

}  // namespace
}  // namespace calib::base
