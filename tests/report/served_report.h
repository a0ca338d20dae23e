// The report as calibd serves it: an in-process calibd (calib_server_lib) on a loopback
// port, the cell of RenderedCellOptions() uploaded scan by scan over gRPC (plus a flat
// plate, rejected by the server's estimator), a calibration with the paper's split and 4
// folds watched to the end, then GetJobReport.
#ifndef CALIB_TESTS_REPORT_SERVED_REPORT_H_
#define CALIB_TESTS_REPORT_SERVED_REPORT_H_

#include <string>

#include "absl/status/statusor.h"
#include "calib/v1/job.pb.h"

namespace calib::report::testing {

struct ServedReport {
  calib::v1::Job job;  // the finished job (the last WatchJob message), with its result
  calib::v1::JobReport report;
  int accepted_scans = 0;
};

// `data_dir`: calibd's data directory (must not exist or be empty). Errors name the step.
absl::StatusOr<ServedReport> ReportThroughCalibd(const std::string& data_dir);

}  // namespace calib::report::testing

#endif  // CALIB_TESTS_REPORT_SERVED_REPORT_H_
