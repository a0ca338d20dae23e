// Request checks shared by the calib.v1 services and the ingest core: gRPC-free, each
// returns an absl::Status whose message names the field and says what to send instead.
#ifndef CALIB_SERVER_VALIDATION_H_
#define CALIB_SERVER_VALIDATION_H_

#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "calib/storage/store.h"
#include "google/protobuf/repeated_field.h"

namespace calib::server {

// The largest page of each List call: that many items of the largest size the string
// limits allow (string_limits.h) stay under a default client's 4 MiB message limit
// (docs/server.md, String limits; tests/server/string_limits_test.cc computes the worst
// case of each item).
inline constexpr int kMaxSessionsPage = 1000;
inline constexpr int kMaxCapturesPage = 1000;
inline constexpr int kMaxJobsPage = 64;

// The page size of a List call: 0 means `default_size`, larger values are clamped to
// `max_size`. InvalidArgument when `requested` is negative.
absl::StatusOr<int> PageSize(int requested, int default_size, int max_size);

// InvalidArgument "<field> is empty" (followed by " (<hint>)" when a hint is given) when
// `value` is empty; OK otherwise.
absl::Status RequireNonEmpty(absl::string_view value, absl::string_view field,
                             absl::string_view hint = "");

// The session a request names. InvalidArgument when `session_id` is empty, NotFound from
// the store when there is no such session.
absl::StatusOr<storage::SessionRecord> LoadSession(storage::Store& store,
                                                   const std::string& session_id);

// Joint angles of one pose, in degrees: exactly `session.joint_count` values, each finite
// and within +-720 deg (a larger value is radians or encoder counts, not degrees).
// InvalidArgument naming the first bad value.
absl::Status CheckJoints(const google::protobuf::RepeatedField<double>& joints_deg,
                         const storage::SessionRecord& session);

// A new capture may take `pose_id` of the session: the id is >= 0 (InvalidArgument) and
// the pose has no capture, or only a rejected one (which the new capture replaces);
// AlreadyExists when it has an accepted capture.
absl::Status CheckPoseFree(storage::Store& store, const std::string& session_id, int pose_id);

// The deadline_seconds of a SubmitCalibration: 0 (the server's default, `default_s`) or a
// finite number of seconds in (0, max_s]. InvalidArgument naming the field, the value and
// the limit (NaN, infinite, negative, over `max_s`: max_job_deadline_seconds).
absl::Status CheckJobDeadline(double deadline_seconds, double default_s, double max_s);

// k-fold cross-validation of a job over `session`'s accepted captures: k_folds 0 or 1 is
// off; otherwise every fold needs at least one held-out pose, and the reference pose is
// never held out, so k_folds <= accepted captures - 1. InvalidArgument with the numbers
// (caught at submit, not after the main fit).
absl::Status CheckKFolds(int k_folds, const storage::SessionRecord& session);

// FailedPrecondition "session 'S' has N accepted captures (R rejected); <purpose> needs at
// least <minimum><detail>: upload more poses" when `session` has fewer than `minimum`
// accepted captures. E.g. purpose "calibration", detail " (the paper uses 64)".
absl::Status RequireAcceptedCaptures(const storage::SessionRecord& session, int minimum,
                                     absl::string_view purpose, absl::string_view detail);

}  // namespace calib::server

#endif  // CALIB_SERVER_VALIDATION_H_
