#include "calib/base/file.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "support/temp_dir.h"

namespace calib::base {
namespace {

using ::testing::HasSubstr;

TEST(ReadFileToString, ReadsEveryByteOfATextOrBinaryFile) {
  testing::TempDir dir;
  const std::string path = dir.File("bytes.bin");
  std::string bytes = "line 1\r\nline 2\n";
  bytes.push_back('\0');
  bytes += "\xff\x01 tail";
  {
    std::ofstream out(path, std::ios::binary);
    out << bytes;
  }
  absl::StatusOr<std::string> read = ReadFileToString(path, "test file");
  ASSERT_TRUE(read.ok()) << read.status();
  EXPECT_EQ(*read, bytes);
}

TEST(ReadFileToString, AnEmptyFileIsAnEmptyString) {
  testing::TempDir dir;
  const std::string path = dir.File("empty");
  { std::ofstream out(path); }
  absl::StatusOr<std::string> read = ReadFileToString(path, "test file");
  ASSERT_TRUE(read.ok()) << read.status();
  EXPECT_EQ(*read, "");
}

TEST(ReadFileToString, AMissingFileIsNotFoundNamingWhatWhereAndWhy) {
  testing::TempDir dir;
  const std::string path = dir.File("missing.yaml");
  absl::StatusOr<std::string> read = ReadFileToString(path, "config file");
  ASSERT_EQ(read.status().code(), absl::StatusCode::kNotFound);
  EXPECT_THAT(read.status().message(), HasSubstr("config file '" + path + "' cannot be read"));
  EXPECT_THAT(read.status().message(), HasSubstr("No such file or directory"));
}

TEST(WriteStringToFile, WritesThenReplaces) {
  testing::TempDir dir;
  const std::string path = dir.File("out.txt");
  ASSERT_TRUE(WriteStringToFile(path, "a longer first text\n").ok());
  ASSERT_TRUE(WriteStringToFile(path, "short").ok());
  absl::StatusOr<std::string> read = ReadFileToString(path, "out");
  ASSERT_TRUE(read.ok()) << read.status();
  EXPECT_EQ(*read, "short");  // truncated, not overwritten in place
}

TEST(WriteStringToFile, AMissingDirectoryIsNotFoundNamingThePath) {
  testing::TempDir dir;
  const std::string path = dir.File("no-such-dir/out.txt");
  const absl::Status s = WriteStringToFile(path, "x");
  ASSERT_EQ(s.code(), absl::StatusCode::kNotFound);
  EXPECT_THAT(s.message(), HasSubstr("cannot write '" + path + "'"));
  EXPECT_THAT(s.message(), HasSubstr("No such file or directory"));
  EXPECT_FALSE(std::filesystem::exists(path));
}

}  // namespace
}  // namespace calib::base
