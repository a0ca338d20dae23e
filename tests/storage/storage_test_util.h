// Shared helpers of the storage tests: a per-test temporary directory, sample records and
// scans, and raw SQLite access that bypasses the Store (to check what is really on disk).
#ifndef CALIB_TESTS_STORAGE_STORAGE_TEST_UTIL_H_
#define CALIB_TESTS_STORAGE_STORAGE_TEST_UTIL_H_

#include <cstdint>
#include <filesystem>
#include <string>

#include "calib/storage/records.h"
#include "support/temp_dir.h"

namespace calib::storage::testutil {

// The per-test temporary directory of all tests (tests/support/temp_dir.h).
using ::calib::testing::TempDir;

// A valid session (rb5-850, 6 joints, 50 mm jig).
SessionRecord NewSession();
// An accepted capture at `pose` with joint angles that need all 17 digits.
CaptureRecord NewCapture(const std::string& session, int pose);
// `n` packed float32 xyz points of a noisy plane patch (like a real scan), from `seed`.
std::string SyntheticScan(int n, unsigned seed);

// Runs `sql` on the database file at `db_path` through its own SQLite connection;
// returns SQLite's error message, empty on success.
std::string RawExec(const std::string& db_path, const std::string& sql);
// The first column of the first row of `sql` as an integer (-1 when there is no row).
int64_t RawQueryInt(const std::string& db_path, const std::string& sql);
// The first column of the first row of `sql` as text ("<no row>" when there is none).
std::string RawQueryText(const std::string& db_path, const std::string& sql);
// SELECT COUNT(*) FROM `table`.
int CountRows(const std::string& db_path, const std::string& table);

}  // namespace calib::storage::testutil

#endif  // CALIB_TESTS_STORAGE_STORAGE_TEST_UTIL_H_
