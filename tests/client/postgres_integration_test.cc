// calibd on PostgreSQL (--database-url), end to end through calibctl: a simulated cell's
// scans uploaded, one calibration run, the data in the database (not in data_dir), and
// all of it still there after a restart. Runs under scripts/with-postgres.sh (CTest does);
// without CALIB_TEST_POSTGRES_URL it fails saying so.
#include <gtest/gtest.h>

#include <cstdint>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "nlohmann/json.hpp"
#include "process_test.h"
#include "support/postgres_test_fixture.h"

namespace calib {
namespace {

class PostgresIntegrationTest : public testing::PostgresTest {
 protected:
  void SetUp() override {
    ASSERT_NO_FATAL_FAILURE(PostgresTest::SetUp());
    data_dir_ = root_.path() + "/data";
    StartServer();
  }
  void TearDown() override {
    if (HasFailure() && server_.running()) std::cerr << server_.ReadLog() << "\n";
  }
  void StartServer() {
    absl::Status s = server_.Start(kCalibd, data_dir_, {"--database-url", url_});
    ASSERT_TRUE(s.ok()) << s;
  }
  RunResult Calibctl(std::vector<std::string> args) {
    args.insert(args.begin(), {"--server", server_.address(), "--quiet"});
    return RunProcess(kCalibctl, args, {}, 180);
  }
  int64_t Count(const std::string& table) { return QueryInt("SELECT COUNT(*) FROM " + table); }

  std::string data_dir_;
  CalibdProcess server_;
};

TEST_F(PostgresIntegrationTest, UploadAndCalibrateOneSession) {
  std::string session;
  ASSERT_NO_FATAL_FAILURE(SimulateAndUpload(server_, root_.path() + "/dataset", 24, 5, &session));
  ASSERT_FALSE(session.empty());

  RunResult cal = Calibctl({"calibrate", "-s", session, "--wait", "--json"});
  ASSERT_EQ(cal.exit_code, 0) << cal.err;
  const nlohmann::json job = nlohmann::json::parse(cal.out);
  EXPECT_EQ(job["state"], "JOB_STATE_SUCCEEDED");
  ASSERT_TRUE(job["result"]["parameters"].is_array());
  const std::string job_id = job["job_id"];

  // The store is the database: every capture with its scan, the job and its result are
  // rows there, and data_dir holds no SQLite file.
  EXPECT_EQ(Count("captures"), 24);
  EXPECT_EQ(Count("scans"), 24);
  EXPECT_EQ(Count("jobs"), 1);
  EXPECT_EQ(Count("results"), 1);
  EXPECT_FALSE(std::filesystem::exists(data_dir_ + "/calib.db"));

  // A restarted calibd (a new connection) serves the same session and result.
  ASSERT_TRUE(server_.Stop().ok());
  StartServer();
  RunResult list = Calibctl({"captures", "list", "-s", session, "--json"});
  ASSERT_EQ(list.exit_code, 0) << list.err;
  EXPECT_EQ(nlohmann::json::parse(list.out).size(), 24u);
  RunResult result = Calibctl({"result", job_id, "--json"});
  ASSERT_EQ(result.exit_code, 0) << result.err;
  EXPECT_TRUE(nlohmann::json::parse(result.out)["parameters"].is_array());
}

}  // namespace
}  // namespace calib
