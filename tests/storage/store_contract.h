// The Store contract suite: tests that any backend of calib::storage::Store must pass,
// written against the interface only. A backend's test file instantiates it with a
// factory:
//
//   INSTANTIATE_TEST_SUITE_P(Sqlite, StoreContractTest,
//                            ::testing::Values(StoreBackend{"sqlite", OpenMySqlite}),
//                            StoreBackendName);
#ifndef CALIB_TESTS_STORAGE_STORE_CONTRACT_H_
#define CALIB_TESTS_STORAGE_STORE_CONTRACT_H_

#include <cstdint>
#include <functional>
#include <memory>
#include <ostream>
#include <string>

#include "absl/status/statusor.h"
#include "calib/storage/store.h"
#include "gtest/gtest.h"
#include "storage_test_util.h"

namespace calib::storage {

// How the suite gets stores of one backend.
struct StoreBackend {
  std::string name;  // the test-name suffix
  // Opens the store whose data lives in (or is named after) directory `dir`: an empty
  // store the first time, the same data when called again with the same `dir`.
  std::function<absl::StatusOr<std::unique_ptr<Store>>(const std::string& dir)> open;
};

// gtest prints a parameter with this (the backend's name).
inline void PrintTo(const StoreBackend& backend, std::ostream* os) { *os << backend.name; }

inline std::string StoreBackendName(const ::testing::TestParamInfo<StoreBackend>& info) {
  return info.param.name;
}

class StoreContractTest : public ::testing::TestWithParam<StoreBackend> {
 protected:
  void SetUp() override {
    store_ = Open();
    ASSERT_NE(store_, nullptr);
  }

  // A new handle on this test's store (the data of earlier handles included).
  std::unique_ptr<Store> Open() {
    absl::StatusOr<std::unique_ptr<Store>> s = GetParam().open(dir_.path());
    EXPECT_TRUE(s.ok()) << s.status();
    return s.ok() ? *std::move(s) : nullptr;
  }

  // Closes the store and opens it again.
  void Reopen() {
    store_.reset();
    store_ = Open();
    ASSERT_NE(store_, nullptr);
  }

  // A new session's id (fails the test when the store refuses it).
  std::string AddSession() {
    absl::StatusOr<SessionRecord> s = store_->CreateSession(testutil::NewSession());
    EXPECT_TRUE(s.ok()) << s.status();
    return s.ok() ? s->session_id : std::string();
  }

  // Stores NewCapture(session_id, pose) with `scan` (its point_count to match) and returns
  // the record as given (fails the test when the store refuses it).
  CaptureRecord AddScanCapture(const std::string& session_id, int pose, const std::string& scan) {
    CaptureRecord c = testutil::NewCapture(session_id, pose);
    c.point_count = static_cast<int64_t>(scan.size() / 12);
    absl::StatusOr<CaptureRecord> stored = store_->CreateCapture(c, scan);
    EXPECT_TRUE(stored.ok()) << stored.status();
    return c;
  }

  testutil::TempDir dir_;
  std::unique_ptr<Store> store_;
};

}  // namespace calib::storage

#endif  // CALIB_TESTS_STORAGE_STORE_CONTRACT_H_
