// Tests of DataDirLock in one process (two real calibd processes: tests/client/
// calibd_process_test.cc).
#include "server/data_dir_lock.h"

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>

#include "absl/strings/str_cat.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "test_util.h"

namespace calib::server {
namespace {

using ::testing::HasSubstr;

class DataDirLockTest : public testutil::TestWithTempDir {
 protected:
  void SetUp() override {
    dir_ = TempPath("data");
    std::filesystem::create_directories(dir_);
  }
  std::string dir_;
};

std::string ReadFile(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

TEST_F(DataDirLockTest, TheLockFileNamesTheHolder) {
  absl::StatusOr<std::unique_ptr<DataDirLock>> lock = DataDirLock::Acquire(dir_);
  ASSERT_TRUE(lock.ok()) << lock.status();
  EXPECT_EQ((*lock)->path(), dir_ + "/LOCK");
  EXPECT_THAT(ReadFile(dir_ + "/LOCK"), HasSubstr(absl::StrCat("pid ", ::getpid(), " host ")));
}

TEST_F(DataDirLockTest, ASecondLockIsRefusedNamingTheHolderUntilTheFirstIsReleased) {
  absl::StatusOr<std::unique_ptr<DataDirLock>> first = DataDirLock::Acquire(dir_);
  ASSERT_TRUE(first.ok()) << first.status();
  absl::StatusOr<std::unique_ptr<DataDirLock>> second = DataDirLock::Acquire(dir_);
  ASSERT_FALSE(second.ok());
  EXPECT_EQ(second.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_TRUE(IsDataDirInUse(second.status()));
  EXPECT_THAT(second.status().message(), HasSubstr(absl::StrCat("pid ", ::getpid())));
  EXPECT_THAT(second.status().message(), HasSubstr(dir_));
  // The refused attempt left the holder's content alone.
  EXPECT_THAT(ReadFile(dir_ + "/LOCK"), HasSubstr(absl::StrCat("pid ", ::getpid())));

  first->reset();
  absl::StatusOr<std::unique_ptr<DataDirLock>> third = DataDirLock::Acquire(dir_);
  EXPECT_TRUE(third.ok()) << third.status();
}

TEST_F(DataDirLockTest, OtherErrorsAreNotInUse) {
  absl::StatusOr<std::unique_ptr<DataDirLock>> lock = DataDirLock::Acquire(dir_ + "/missing");
  ASSERT_FALSE(lock.ok());
  EXPECT_EQ(lock.status().code(), absl::StatusCode::kInternal);
  EXPECT_FALSE(IsDataDirInUse(lock.status()));
  EXPECT_FALSE(IsDataDirInUse(absl::FailedPreconditionError("x")));
}

}  // namespace
}  // namespace calib::server
