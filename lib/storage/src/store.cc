// The backend-independent definitions of store.h and records.h.
#include "calib/storage/store.h"

#include <iterator>

#include "absl/status/status.h"
#include "absl/strings/str_format.h"
#include "calib/base/status_macros.h"
#include "calib/storage/records.h"

namespace calib::storage {
namespace {

absl::Status CheckInRange(const char* field, int value, int lo, int hi) {
  if (value >= lo && value <= hi) return absl::OkStatus();
  return absl::InvalidArgumentError(
      absl::StrFormat("OpenOptions.%s %d is not in [%d, %d]", field, value, lo, hi));
}

// Indexed by the JobState value.
constexpr const char* kJobStateNames[] = {"UNKNOWN",   "QUEUED", "RUNNING",
                                          "SUCCEEDED", "FAILED", "CANCELLED"};

}  // namespace

absl::Status OpenOptions::Validate() const {
  RETURN_IF_ERROR(
      CheckInRange("target_schema_version", target_schema_version, 1, kLatestSchemaVersion));
  if (busy_timeout_ms < 0) {
    return absl::InvalidArgumentError(
        absl::StrFormat("OpenOptions.busy_timeout_ms %d is negative", busy_timeout_ms));
  }
  return CheckInRange("scan_compression_level", scan_compression_level,
                      kMinScanCompressionLevel, 9);
}

bool IsTerminal(JobState state) {
  return state == JobState::kSucceeded || state == JobState::kFailed ||
         state == JobState::kCancelled;
}

const char* JobStateName(JobState state) {
  const int i = static_cast<int>(state);
  return i > 0 && i < static_cast<int>(std::size(kJobStateNames)) ? kJobStateNames[i]
                                                                  : kJobStateNames[0];
}

}  // namespace calib::storage
