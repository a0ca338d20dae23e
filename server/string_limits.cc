#include "server/string_limits.h"

#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "google/protobuf/descriptor.h"
#include "google/protobuf/message.h"

namespace calib::server {
namespace {

namespace pb = ::google::protobuf;

constexpr FieldLimit kId{kIdMaxBytes, kDefaultMaxCount, "an id"};
constexpr FieldLimit kName{kIdMaxBytes, kDefaultMaxCount, "a name"};
constexpr FieldLimit kPageToken{kIdMaxBytes, kDefaultMaxCount, "a page token"};
constexpr FieldLimit kLabel{kLabelMaxBytes, kDefaultMaxCount, "a display name"};
constexpr FieldLimit kModelText{kModelTextMaxBytes, kDefaultMaxCount, "a robot model file"};
constexpr FieldLimit kUrdfText{kUrdfTextMaxBytes, kDefaultMaxCount, "a URDF document"};
constexpr FieldLimit kParameterNames{kIdMaxBytes, kParameterNamesMaxCount, "parameter names"};
constexpr FieldLimit kJoints{0, kJointsMaxCount, "joint angles"};
constexpr FieldLimit kPoseIds{0, kPoseIdsMaxCount, "pose ids"};
constexpr FieldLimit kMarkers{0, kMarkersMaxCount, "markers"};
constexpr FieldLimit kCompensationTargets{0, kCompensationTargetsMaxCount, "compensation targets"};
constexpr FieldLimit kScanData{0, kDefaultMaxCount, "scan data"};
constexpr FieldLimit kDefault{kIdMaxBytes, kDefaultMaxCount, "a value"};

FieldLimits MakeRequestFieldLimits() {
  FieldLimits t;
  auto add = [&t](absl::string_view message, absl::string_view field, const FieldLimit& limit) {
    t.emplace(absl::StrCat("calib.v1.", message, ".", field), limit);
  };
  // RobotService
  add("GetRobotModelRequest", "name", kName);
  add("CreateRobotModelRequest", "name", kName);
  add("CreateRobotModelRequest", "model_text", kModelText);
  add("CreateRobotModelRequest", "urdf_text", kUrdfText);
  add("CreateRobotModelRequest", "base_link", kName);
  add("CreateRobotModelRequest", "tip_link", kName);
  // SessionService
  add("CreateSessionRequest", "robot_model", kName);
  add("CreateSessionRequest", "display_name", kLabel);
  add("GetSessionRequest", "session_id", kId);
  add("ListSessionsRequest", "page_token", kPageToken);
  add("DeleteSessionRequest", "session_id", kId);
  // CaptureService
  add("UploadCaptureHeader", "session_id", kId);
  add("UploadCaptureHeader", "joints_deg", kJoints);
  add("UploadCaptureRequest", "chunk", kScanData);
  add("AddMeasuredCaptureRequest", "session_id", kId);
  add("AddMeasuredCaptureRequest", "joints_deg", kJoints);
  add("AddMeasuredCaptureRequest", "markers", kMarkers);
  add("GetCaptureRequest", "session_id", kId);
  add("ListCapturesRequest", "session_id", kId);
  add("ListCapturesRequest", "page_token", kPageToken);
  add("DeleteCaptureRequest", "session_id", kId);
  add("ReprocessCaptureRequest", "session_id", kId);
  // CalibrationService
  add("SubmitCalibrationRequest", "session_id", kId);
  add("SubmitCalibrationRequest", "display_name", kLabel);
  add("CalibrationOptions", "pinned_parameters", kParameterNames);
  add("CalibrationOptions", "freed_parameters", kParameterNames);
  add("CalibrationOptions", "marker_offsets_mm", kMarkers);
  add("Split", "test_pose_ids", kPoseIds);
  add("Split", "train_pose_ids", kPoseIds);
  add("GetJobRequest", "job_id", kId);
  add("ListJobsRequest", "session_id", kId);
  add("ListJobsRequest", "page_token", kPageToken);
  add("CancelJobRequest", "job_id", kId);
  add("WatchJobRequest", "job_id", kId);
  add("GetJobResultRequest", "job_id", kId);
  add("GetJobReportRequest", "job_id", kId);
  add("VerifyRequest", "session_id", kId);
  add("VerifyRequest", "job_id", kId);
  add("VerifyRequest", "model_text", kModelText);
  add("VerifyRequest", "robot_model", kName);
  // PlanningService
  add("PlanPosesRequest", "robot_name", kName);
  // CompensationService
  add("CompensateRequest", "job_id", kId);
  add("CompensateRequest", "model_text", kModelText);
  add("CompensateRequest", "nominal_robot_model", kName);
  add("CompensateRequest", "nominal_model_text", kModelText);
  add("CompensateRequest", "targets", kCompensationTargets);
  add("CompensationTarget", "joints_deg", kJoints);
  return t;
}

const FieldLimit& LimitOf(const pb::FieldDescriptor& field, const FieldLimits& limits) {
  const auto it = limits.find(field.full_name());
  return it == limits.end() ? kDefault : it->second;
}

bool IsText(const pb::FieldDescriptor& field) {
  return field.type() == pb::FieldDescriptor::TYPE_STRING ||
         field.type() == pb::FieldDescriptor::TYPE_BYTES;
}

absl::Status CheckLength(const std::string& value, const std::string& path,
                         const FieldLimit& limit) {
  if (limit.max_bytes == 0 || value.size() <= limit.max_bytes) return absl::OkStatus();
  return absl::InvalidArgumentError(absl::StrFormat(
      "%s is %d bytes, over its limit of %d bytes for %s: send at most %d bytes (docs/server.md, "
      "String limits)",
      path, value.size(), limit.max_bytes, limit.what, limit.max_bytes));
}

// Deeper than the calib.v1 messages nest (4 levels); the parser stops at 100.
constexpr int kMaxDepth = 16;

absl::Status Walk(const pb::Message& message, const std::string& path, const FieldLimits& limits,
                  int depth) {
  if (depth > kMaxDepth) {
    return absl::InvalidArgumentError(
        absl::StrFormat("%s nests messages deeper than %d levels", path, kMaxDepth));
  }
  const pb::Reflection& r = *message.GetReflection();
  std::vector<const pb::FieldDescriptor*> fields;
  r.ListFields(message, &fields);  // the set fields only
  for (const pb::FieldDescriptor* f : fields) {
    const FieldLimit& limit = LimitOf(*f, limits);
    const std::string name = absl::StrCat(path, ".", f->name());
    std::string scratch;
    if (!f->is_repeated()) {
      if (IsText(*f)) {
        if (absl::Status s = CheckLength(r.GetStringReference(message, f, &scratch), name, limit);
            !s.ok()) {
          return s;
        }
      } else if (f->cpp_type() == pb::FieldDescriptor::CPPTYPE_MESSAGE) {
        if (absl::Status s = Walk(r.GetMessage(message, f), name, limits, depth + 1); !s.ok()) {
          return s;
        }
      }
      continue;
    }
    const int n = r.FieldSize(message, f);
    if (n > limit.max_count) {
      return absl::InvalidArgumentError(absl::StrFormat(
          "%s has %d values, over its limit of %d %s: send at most %d (docs/server.md, String "
          "limits)",
          name, n, limit.max_count, limit.what, limit.max_count));
    }
    // Repeated numbers have only the count limit: no element to look at.
    if (!IsText(*f) && f->cpp_type() != pb::FieldDescriptor::CPPTYPE_MESSAGE) continue;
    for (int i = 0; i < n; ++i) {
      const std::string item = absl::StrCat(name, "[", i, "]");
      absl::Status s;
      if (IsText(*f)) {
        s = CheckLength(r.GetRepeatedStringReference(message, f, i, &scratch), item, limit);
      } else if (f->cpp_type() == pb::FieldDescriptor::CPPTYPE_MESSAGE) {
        s = Walk(r.GetRepeatedMessage(message, f, i), item, limits, depth + 1);
      }
      if (!s.ok()) return s;
    }
  }
  return absl::OkStatus();
}

}  // namespace

const FieldLimits& RequestFieldLimits() {
  static const FieldLimits* const limits = new FieldLimits(MakeRequestFieldLimits());
  return *limits;
}

absl::Status CheckFieldLimits(const pb::Message& message, const FieldLimits& limits) {
  return Walk(message, message.GetDescriptor()->name(), limits, 0);
}

absl::Status CheckRequestLimits(const pb::Message& request) {
  return CheckFieldLimits(request, RequestFieldLimits());
}

}  // namespace calib::server
