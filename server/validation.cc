#include "server/validation.h"

#include <algorithm>
#include <cmath>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "calib/base/status_macros.h"
#include "calib/base/text.h"

namespace calib::server {

absl::StatusOr<int> PageSize(int requested, int default_size, int max_size) {
  if (requested < 0) {
    return absl::InvalidArgumentError(
        absl::StrFormat("page_size %d is negative (0 = the default %d)", requested, default_size));
  }
  if (requested == 0) return default_size;
  return std::min(requested, max_size);
}

absl::Status RequireNonEmpty(absl::string_view value, absl::string_view field,
                             absl::string_view hint) {
  if (!value.empty()) return absl::OkStatus();
  return absl::InvalidArgumentError(hint.empty() ? absl::StrCat(field, " is empty")
                                                 : absl::StrCat(field, " is empty (", hint, ")"));
}

absl::StatusOr<storage::SessionRecord> LoadSession(storage::Store& store,
                                                   const std::string& session_id) {
  RETURN_IF_ERROR(RequireNonEmpty(session_id, "session_id", "CreateSession returns one"));
  return store.GetSession(session_id);
}

absl::Status CheckJoints(const google::protobuf::RepeatedField<double>& joints_deg,
                         const storage::SessionRecord& session) {
  if (joints_deg.size() != session.joint_count) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "joints_deg has %d values, but robot model '%s' of session '%s' has %d joints",
        joints_deg.size(), base::QuoteForMessage(session.robot_model),
        base::QuoteForMessage(session.session_id), session.joint_count));
  }
  for (int i = 0; i < joints_deg.size(); ++i) {
    if (!std::isfinite(joints_deg[i])) {
      return absl::InvalidArgumentError(
          absl::StrFormat("joints_deg[%d] is not finite (%g)", i, joints_deg[i]));
    }
    if (std::abs(joints_deg[i]) > 720) {
      return absl::InvalidArgumentError(absl::StrFormat(
          "joints_deg[%d] = %g deg is not a joint angle in degrees (|q| > 720): send degrees, "
          "not radians or encoder counts",
          i, joints_deg[i]));
    }
  }
  return absl::OkStatus();
}

absl::Status CheckPoseFree(storage::Store& store, const std::string& session_id, int pose_id) {
  if (pose_id < 0) {
    return absl::InvalidArgumentError(
        absl::StrFormat("pose_id %d is negative: pose ids are >= 0", pose_id));
  }
  absl::StatusOr<storage::CaptureRecord> existing = store.GetCapture(session_id, pose_id);
  if (existing.ok() && existing->state != storage::CaptureState::kRejected) {
    return absl::AlreadyExistsError(
        absl::StrFormat("session '%s' already has an accepted capture at pose_id %d: delete it "
                        "(DeleteCapture) to replace it, or use another pose_id",
                        base::QuoteForMessage(session_id), pose_id));
  }
  return absl::OkStatus();
}

absl::Status CheckJobDeadline(double deadline_seconds, double default_s, double max_s) {
  if (!std::isfinite(deadline_seconds) || deadline_seconds < 0) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "deadline_seconds %g must be >= 0 (0 = server default %g s)", deadline_seconds, default_s));
  }
  if (deadline_seconds > max_s) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "deadline_seconds %g exceeds this server's limit of %g s (max_job_deadline_seconds): "
        "ask for at most %g, or 0 for the default %g s",
        deadline_seconds, max_s, max_s, default_s));
  }
  return absl::OkStatus();
}

absl::Status CheckKFolds(int k_folds, const storage::SessionRecord& session) {
  const int usable = session.accepted_capture_count - 1;  // all but the reference pose
  if (k_folds < 2 || k_folds <= usable) return absl::OkStatus();
  return absl::InvalidArgumentError(absl::StrFormat(
      "k_folds %d exceeds the %d non-reference poses of session '%s' (%d accepted captures, "
      "one is the reference): use k_folds <= %d, 0 for no cross-validation, or upload more "
      "poses",
      k_folds, usable, base::QuoteForMessage(session.session_id), session.accepted_capture_count,
      usable));
}

absl::Status RequireAcceptedCaptures(const storage::SessionRecord& session, int minimum,
                                     absl::string_view purpose, absl::string_view detail) {
  if (session.accepted_capture_count >= minimum) return absl::OkStatus();
  return absl::FailedPreconditionError(absl::StrFormat(
      "session '%s' has %d accepted captures (%d rejected); %s needs at least %d%s: upload "
      "more poses",
      session.session_id, session.accepted_capture_count,
      session.capture_count - session.accepted_capture_count, purpose, minimum, detail));
}

}  // namespace calib::server
