// The sections of the report page, each a self-contained piece of HTML (see report.h for
// what the page shows). sections_result.cc: summary, parameters, iterations, k-fold;
// sections_data.cc: per-pose errors, captures; sections_job.cc: job state, provenance.
#ifndef CALIB_REPORT_SRC_SECTIONS_H_
#define CALIB_REPORT_SRC_SECTIONS_H_

#include <string>
#include <vector>

#include "absl/strings/string_view.h"
#include "calib/report/report.h"
#include "calib/v1/capture.pb.h"
#include "calib/v1/job.pb.h"

namespace calib::report::internal {

// "levenberg marquardt" for ("METHOD_LEVENBERG_MARQUARDT", "METHOD_"); `unspecified`
// for the zero value.
std::string EnumLabel(const std::string& proto_name, absl::string_view prefix,
                      absl::string_view unspecified);

// RFC 3339 UTC, or "-" when unset.
std::string TimeText(const google::protobuf::Timestamp& t);

// Summary (robot, session, method, figures, statistics) and the verdict.
std::string SummarySection(const ReportInput& input, const calib::v1::CalibrationResult& result,
                           const ReportOptions& options);
// Parameter table, +-2 sigma error bars, correlation matrix.
std::string ParameterSection(const calib::v1::CalibrationResult& result,
                             const ReportOptions& options);
std::string HistorySection(const calib::v1::CalibrationResult& result);
std::string KFoldSection(const calib::v1::CalibrationResult& result);

// Distance errors per pose (Fig. 15), histograms (Fig. 16), errors against joint angles.
std::string PoseErrorSections(const calib::v1::CalibrationResult& result,
                              const std::vector<const calib::v1::Capture*>& captures);
// Per-capture apex quality: a table, and with `chart` a bar chart of the fit RMS.
std::string CaptureSection(const std::vector<const calib::v1::Capture*>& captures, bool chart);

// What happened to a job that did not succeed (or is not done yet).
std::string JobStateSection(const calib::v1::Job& job);
// calib version, request, dataset fingerprint, timestamps.
std::string ProvenanceSection(const ReportInput& input, absl::Time generated_at);

// FNV-1a 64 of the captures in pose order (pose id, state, joints, apex): a fingerprint
// of the dataset, "fnv1a64:<16 hex digits>". Not cryptographic.
std::string DatasetFingerprint(const std::vector<const calib::v1::Capture*>& captures);

}  // namespace calib::report::internal

#endif  // CALIB_REPORT_SRC_SECTIONS_H_
