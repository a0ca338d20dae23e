// The SQLite store's raw scans as files beside the database (lib/storage/src/scan_files.h),
// checked from outside: the folder's files and the raw scans table, read with a second
// SQLite connection and the file system, never through the store alone.
#include <filesystem>
#include <fstream>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "calib/base/file.h"
#include "calib/storage/scan_codec.h"
#include "calib/storage/sqlite_store.h"
#include "calib/storage/store.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "storage_test_util.h"

namespace calib::storage {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using testutil::CountRows;
using testutil::NewCapture;
using testutil::NewSession;
using testutil::RawQueryText;
using testutil::SyntheticScan;
using testutil::TempDir;

std::unique_ptr<Store> OpenScanStoreOrDie(const std::string& path, const OpenOptions& o = {}) {
  absl::StatusOr<std::unique_ptr<Store>> s = OpenSqliteStore(path, o);
  EXPECT_TRUE(s.ok()) << s.status();
  return s.ok() ? *std::move(s) : nullptr;
}

// The names of the files in `dir` (none when it does not exist).
std::set<std::string> FilesIn(const std::string& dir) {
  std::set<std::string> names;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) names.insert(e.path().filename().string());
  return names;
}

CaptureRecord ScanCapture(const std::string& session, int pose) {
  CaptureRecord c = NewCapture(session, pose);
  c.source = CaptureSource::kScan;
  c.point_count = 500;
  return c;
}

class ScanFilesTest : public ::testing::Test {
 protected:
  void SetUp() override {
    store_ = OpenScanStoreOrDie(path_);
    ASSERT_NE(store_, nullptr);
    session_ = store_->CreateSession(NewSession())->session_id;
  }
  // The file_name column of the scan at `pose` ("" for NULL).
  std::string FileColumn(int pose) const {
    return RawQueryText(
        path_, "SELECT ifnull(file_name, '') FROM scans WHERE pose_id = " + std::to_string(pose));
  }

  TempDir dir_;
  const std::string path_ = dir_.File("calib.db");
  const std::string folder_ = path_ + "-scans";
  std::unique_ptr<Store> store_;
  std::string session_;
};

// A scan is one file in calib.db-scans holding exactly its encoded bytes (the zstd frame
// that DecodeScan reads back to the raw points); the row names it and holds no data.
TEST_F(ScanFilesTest, AScanIsAFileBesideTheDatabaseNamedByItsRow) {
  EXPECT_EQ(ScanFolderOf(path_), folder_);
  const std::string raw = SyntheticScan(500, 3);
  ASSERT_TRUE(store_->CreateCapture(ScanCapture(session_, 4), raw).ok());
  const std::set<std::string> files = FilesIn(folder_);
  ASSERT_EQ(files.size(), 1u);
  const std::string name = *files.begin();
  EXPECT_THAT(name, ::testing::MatchesRegex("[0-9a-f]{16}\\.scan"));
  EXPECT_EQ(FileColumn(4), name);
  EXPECT_EQ(RawQueryText(path_, "SELECT length(data) FROM scans"), "0");
  EXPECT_EQ(RawQueryText(path_, "SELECT raw_size FROM scans"), std::to_string(raw.size()));

  absl::StatusOr<std::string> bytes = base::ReadFileToString(folder_ + "/" + name, "scan");
  ASSERT_TRUE(bytes.ok()) << bytes.status();
  EncodedScan stored;
  stored.codec = RawQueryText(path_, "SELECT codec FROM scans");
  stored.raw_size = static_cast<int64_t>(raw.size());
  stored.data = *bytes;
  absl::StatusOr<std::string> decoded = DecodeScan(stored);
  ASSERT_TRUE(decoded.ok()) << decoded.status();
  EXPECT_EQ(*decoded, raw);
  absl::StatusOr<std::string> read = store_->GetCaptureScan(session_, 4);
  ASSERT_TRUE(read.ok()) << read.status();
  EXPECT_EQ(*read, raw);
}

TEST_F(ScanFilesTest, DeletingACaptureOrItsSessionRemovesTheScanFiles) {
  for (int pose : {1, 2, 3}) {
    ASSERT_TRUE(store_->CreateCapture(ScanCapture(session_, pose), SyntheticScan(300, pose)).ok());
  }
  ASSERT_EQ(FilesIn(folder_).size(), 3u);
  const std::string second = FileColumn(2);
  ASSERT_TRUE(store_->DeleteCapture(session_, 2).ok());
  EXPECT_EQ(FilesIn(folder_).size(), 2u);
  EXPECT_EQ(FilesIn(folder_).count(second), 0u);
  // Another session's scan stays when this one goes.
  const std::string other = store_->CreateSession(NewSession())->session_id;
  ASSERT_TRUE(store_->CreateCapture(ScanCapture(other, 1), SyntheticScan(300, 9)).ok());
  ASSERT_TRUE(store_->DeleteSession(session_).ok());
  EXPECT_EQ(CountRows(path_, "scans"), 1);
  const std::set<std::string> left = FilesIn(folder_);
  ASSERT_EQ(left.size(), 1u);
  EXPECT_EQ(*left.begin(), RawQueryText(path_, "SELECT file_name FROM scans"));
}

// A rejected capture replaced by a new upload: the old scan's file goes, the new one stays.
TEST_F(ScanFilesTest, ReplacingARejectedCaptureReplacesItsFile) {
  CaptureRecord rejected = ScanCapture(session_, 5);
  rejected.state = CaptureState::kRejected;
  rejected.rejection_reason = "no jig";
  ASSERT_TRUE(store_->CreateCapture(rejected, SyntheticScan(300, 1)).ok());
  const std::string old_file = FileColumn(5);
  const std::string raw = SyntheticScan(400, 2);
  ASSERT_TRUE(store_->CreateCapture(ScanCapture(session_, 5), raw).ok());
  const std::string new_file = FileColumn(5);
  EXPECT_NE(new_file, old_file);
  EXPECT_EQ(FilesIn(folder_), std::set<std::string>{new_file});
  EXPECT_EQ(*store_->GetCaptureScan(session_, 5), raw);
}

// A write that fails after the file was written (at each statement of the transaction)
// or is refused (a duplicate pose) leaves neither a row nor a file.
TEST_F(ScanFilesTest, AFailedOrRefusedWriteLeavesNoFile) {
  for (int statement = 0; statement < 4; ++statement) {
    store_->FailNextWriteForTesting(statement);
    EXPECT_FALSE(store_->CreateCapture(ScanCapture(session_, 1), SyntheticScan(300, 1)).ok())
        << "statement " << statement;
    EXPECT_EQ(CountRows(path_, "captures"), 0);
    EXPECT_TRUE(FilesIn(folder_).empty()) << "statement " << statement;
  }
  ASSERT_TRUE(store_->CreateCapture(ScanCapture(session_, 1), SyntheticScan(300, 1)).ok());
  const std::set<std::string> one = FilesIn(folder_);
  EXPECT_EQ(store_->CreateCapture(ScanCapture(session_, 1), SyntheticScan(300, 2)).status().code(),
            absl::StatusCode::kAlreadyExists);
  EXPECT_EQ(FilesIn(folder_), one);
}

// Opening removes scan files that no row names (a stop between file and row), and only
// those: the named one and files that are not scan files stay.
TEST_F(ScanFilesTest, OpenRemovesOnlyUnnamedScanFiles) {
  ASSERT_TRUE(store_->CreateCapture(ScanCapture(session_, 1), SyntheticScan(300, 1)).ok());
  const std::string named = FileColumn(1);
  store_.reset();
  for (const char* stray : {"0000000000000001.scan", "7fffffffffffffff.scan", "notes.txt",
                            "0000000000000001.scan.bak"}) {
    std::ofstream(folder_ + "/" + stray) << "x";
  }
  store_ = OpenScanStoreOrDie(path_);
  ASSERT_NE(store_, nullptr);
  EXPECT_EQ(FilesIn(folder_),
            (std::set<std::string>{named, "notes.txt", "0000000000000001.scan.bak"}));
  // Names go on past the largest seen, so a new scan never takes an old name.
  ASSERT_TRUE(store_->CreateCapture(ScanCapture(session_, 2), SyntheticScan(300, 2)).ok());
  EXPECT_EQ(FileColumn(2), "8000000000000000.scan");
  EXPECT_EQ(*store_->GetCaptureScan(session_, 1), SyntheticScan(300, 1));
}

// The database names a file the folder does not have (restored without it): DataLoss
// with the file's name, not a crash or an empty scan.
TEST_F(ScanFilesTest, AMissingFileIsDataLossNamingIt) {
  ASSERT_TRUE(store_->CreateCapture(ScanCapture(session_, 1), SyntheticScan(300, 1)).ok());
  const std::string name = FileColumn(1);
  fs::remove(folder_ + "/" + name);
  absl::StatusOr<std::string> scan = store_->GetCaptureScan(session_, 1);
  EXPECT_EQ(scan.status().code(), absl::StatusCode::kDataLoss);
  EXPECT_THAT(scan.status().message(), HasSubstr(name));
  EXPECT_THAT(scan.status().message(), HasSubstr("scan folder"));
}

// A database of schema 5 kept its scans inside; after the migration they read as before
// and new scans are files.
TEST(ScanFilesMigration, OldScansInTheTableStillReadAndNewOnesAreFiles) {
  TempDir dir;
  const std::string path = dir.File("calib.db");
  const std::string old_raw = SyntheticScan(300, 11);
  std::string session;
  {
    OpenOptions v5;
    v5.target_schema_version = 5;
    auto store = OpenScanStoreOrDie(path, v5);
    ASSERT_NE(store, nullptr);
    session = store->CreateSession(NewSession())->session_id;
    ASSERT_TRUE(store->CreateCapture(ScanCapture(session, 1), old_raw).ok());
  }
  EXPECT_FALSE(fs::exists(path + "-scans"));
  auto store = OpenScanStoreOrDie(path);
  ASSERT_NE(store, nullptr);
  EXPECT_EQ(*store->SchemaVersion(), kLatestSchemaVersion);
  EXPECT_EQ(*store->GetCaptureScan(session, 1), old_raw);
  const std::string new_raw = SyntheticScan(300, 12);
  ASSERT_TRUE(store->CreateCapture(ScanCapture(session, 2), new_raw).ok());
  EXPECT_EQ(RawQueryText(path,
                         "SELECT count(*) FROM scans WHERE file_name IS NULL AND "
                         "length(data) > 0 AND pose_id = 1"),
            "1");
  EXPECT_EQ(FilesIn(path + "-scans").size(), 1u);
  EXPECT_EQ(*store->GetCaptureScan(session, 2), new_raw);
  // Deleting the old capture (no file) works as before.
  EXPECT_TRUE(store->DeleteCapture(session, 1).ok());
  EXPECT_EQ(FilesIn(path + "-scans").size(), 1u);
}

// An in-memory database has no folder: its scans stay in the table.
TEST(ScanFilesInMemory, ScansStayInTheTable) {
  auto store = OpenScanStoreOrDie(":memory:");
  ASSERT_NE(store, nullptr);
  const std::string session = store->CreateSession(NewSession())->session_id;
  const std::string raw = SyntheticScan(300, 5);
  ASSERT_TRUE(store->CreateCapture(ScanCapture(session, 1), raw).ok());
  EXPECT_EQ(*store->GetCaptureScan(session, 1), raw);
  EXPECT_FALSE(fs::exists(":memory:-scans"));
}

}  // namespace
}  // namespace calib::storage
