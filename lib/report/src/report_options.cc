// ReportOptions::Validate and the verdict rule.
#include <cmath>
#include <cstddef>
#include <iterator>
#include <string>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "calib/base/status_macros.h"
#include "calib/report/report.h"
#include "calib/v1/job.pb.h"
#include "html.h"

namespace calib::report {
namespace {

absl::Status CheckRange(const char* field, double value, double lo, bool lo_open, double hi,
                        bool hi_open) {
  const bool ok = std::isfinite(value) && (lo_open ? value > lo : value >= lo) &&
                  (hi_open ? value < hi : value <= hi);
  if (ok) return absl::OkStatus();
  return absl::InvalidArgumentError(absl::StrCat("ReportOptions.", field, " is ", value,
                                                 "; it must be in ", lo_open ? "(" : "[", lo, ", ",
                                                 hi, hi_open ? ")" : "]"));
}

}  // namespace

absl::Status ReportOptions::Validate() const {
  RETURN_IF_ERROR(CheckRange("max_test_rms_after_mm", max_test_rms_after_mm, 0, true, 1000, false));
  RETURN_IF_ERROR(
      CheckRange("min_rms_reduction_percent", min_rms_reduction_percent, 0, false, 100, true));
  return CheckRange("correlation_flag_threshold", correlation_flag_threshold, 0, true, 1, false);
}

const char* VerdictName(Verdict verdict) {
  constexpr const char* kNames[] = {"PASS", "FAIL", "INCONCLUSIVE"};  // enum order
  const auto i = static_cast<size_t>(verdict);
  return i < std::size(kNames) ? kNames[i] : "INCONCLUSIVE";
}

Judgement JudgeResult(const calib::v1::CalibrationResult& result, const ReportOptions& options) {
  using internal::Num;
  Judgement j;
  bool fail = false;
  if (!result.converged()) {
    fail = true;
    j.reasons.push_back(
        absl::StrCat("the solver did not converge (", result.termination_reason(), ")"));
  }
  const calib::v1::ErrorStats& before = result.stats().test_before();
  const calib::v1::ErrorStats& after = result.stats().test_after();
  if (after.count() <= 0) {
    j.reasons.push_back(
        "no held-out poses: accuracy on poses the fit did not see is unknown (submit with a "
        "test fraction > 0 or test pose ids)");
    j.verdict = fail ? Verdict::kFail : Verdict::kInconclusive;
    return j;
  }
  const double rms = after.rms_mm();
  if (rms <= options.max_test_rms_after_mm) {
    j.reasons.push_back(absl::StrCat("held-out RMS after ", Num(rms),
                                     " mm <= ", Num(options.max_test_rms_after_mm), " mm"));
  } else {
    fail = true;
    j.reasons.push_back(absl::StrCat("held-out RMS after ", Num(rms), " mm > ",
                                     Num(options.max_test_rms_after_mm), " mm"));
  }
  const double reduction =
      before.rms_mm() > 0 ? 100.0 * (before.rms_mm() - rms) / before.rms_mm() : 0.0;
  const bool reduced = reduction >= options.min_rms_reduction_percent;
  fail = fail || !reduced;
  j.reasons.push_back(absl::StrCat(
      "held-out RMS reduced by ", Num(reduction, 3), " % (", Num(before.rms_mm()), " -> ", Num(rms),
      " mm) ", reduced ? ">= " : "< ", Num(options.min_rms_reduction_percent, 3), " %"));
  j.verdict = fail ? Verdict::kFail : Verdict::kPass;
  return j;
}

}  // namespace calib::report
