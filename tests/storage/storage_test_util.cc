#include "storage_test_util.h"

#include <sqlite3.h>
#include <stdlib.h>

#include <cstring>
#include <filesystem>
#include <random>
#include <string>

#include "gtest/gtest.h"

namespace calib::storage::testutil {

SessionRecord NewSession() {
  SessionRecord s;
  s.robot_model = "rb5-850";
  s.joint_count = 6;
  s.jig_leg_length_mm = 50;
  s.display_name = "cell 3";
  return s;
}

CaptureRecord NewCapture(const std::string& session, int pose) {
  CaptureRecord c;
  c.session_id = session;
  c.pose_id = pose;
  c.joints_deg = {0.1 * pose, -90.25, 1e-17, 45, -0.3333333333333333, 180};
  c.apex_mm[0] = 1.5;
  c.apex_mm[1] = -2.25;
  c.apex_mm[2] = 700.125;
  c.feature_data = std::string("\0\x01\x02 feature", 11);
  c.point_count = 4;
  return c;
}

std::string SyntheticScan(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> noise(0.f, 0.02f);
  std::uniform_real_distribution<float> u(-50.f, 50.f);
  std::string bytes(static_cast<size_t>(n) * 12, '\0');
  for (int i = 0; i < n; ++i) {
    float p[3] = {u(rng), u(rng), 0};
    p[2] = 700.f + 0.3f * p[0] + noise(rng);
    std::memcpy(bytes.data() + 12 * i, p, 12);
  }
  return bytes;
}

std::string RawExec(const std::string& db_path, const std::string& sql) {
  sqlite3* db = nullptr;
  std::string error;
  if (sqlite3_open_v2(db_path.c_str(), &db, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE, nullptr) !=
      SQLITE_OK) {
    error = db != nullptr ? sqlite3_errmsg(db) : "out of memory";
  } else {
    char* err = nullptr;
    if (sqlite3_exec(db, sql.c_str(), nullptr, nullptr, &err) != SQLITE_OK) {
      error = err != nullptr ? err : "unknown error";
    }
    sqlite3_free(err);
  }
  sqlite3_close(db);
  return error;
}

namespace {

// Runs `sql` on a read-only connection and hands its first row (nullptr when there is
// none) to `read`.
template <typename T, typename Read>
T RawQuery(const std::string& db_path, const std::string& sql, Read read) {
  sqlite3* db = nullptr;
  EXPECT_EQ(sqlite3_open_v2(db_path.c_str(), &db, SQLITE_OPEN_READONLY, nullptr), SQLITE_OK);
  sqlite3_stmt* st = nullptr;
  EXPECT_EQ(sqlite3_prepare_v2(db, sql.c_str(), -1, &st, nullptr), SQLITE_OK)
      << sql << ": " << sqlite3_errmsg(db);
  T v = read(sqlite3_step(st) == SQLITE_ROW ? st : nullptr);
  sqlite3_finalize(st);
  sqlite3_close(db);
  return v;
}

}  // namespace

int64_t RawQueryInt(const std::string& db_path, const std::string& sql) {
  return RawQuery<int64_t>(db_path, sql, [](sqlite3_stmt* row) -> int64_t {
    return row != nullptr ? sqlite3_column_int64(row, 0) : -1;
  });
}

std::string RawQueryText(const std::string& db_path, const std::string& sql) {
  return RawQuery<std::string>(db_path, sql, [](sqlite3_stmt* row) -> std::string {
    if (row == nullptr) return "<no row>";
    const unsigned char* t = sqlite3_column_text(row, 0);
    return t != nullptr ? reinterpret_cast<const char*>(t) : "";
  });
}

int CountRows(const std::string& db_path, const std::string& table) {
  return static_cast<int>(RawQueryInt(db_path, "SELECT COUNT(*) FROM " + table));
}

}  // namespace calib::storage::testutil
