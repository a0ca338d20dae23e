// Length limits of the untrusted strings in calib.v1 requests: every string and bytes
// field of every request message (nested messages and repeated fields included) has a
// limit in one table, and CheckRequestLimits walks a request with protobuf reflection
// (descriptors) and answers INVALID_ARGUMENT naming the first field over its limit, by its
// full path ("SubmitCalibrationRequest.options.pinned_parameters[2]"), with the limit.
// Repeated fields also have a limit on their number of values. Serve (server/handler.h)
// calls it first thing in every handler (before the caller check, which may look the
// session up: the walker reads only the request, and the auth interceptor gives a refused
// call its refusal status whatever the handler answered), and ReadRequest on every message
// of a client stream (docs/server.md "String limits"). Scan data (UploadCaptureRequest.chunk) is
// exempt: the upload assembler bounds it (max_chunk_bytes, max_scan_points).
#ifndef CALIB_SERVER_STRING_LIMITS_H_
#define CALIB_SERVER_STRING_LIMITS_H_

#include <cstddef>
#include <string>

#include "absl/container/flat_hash_map.h"
#include "absl/status/status.h"
#include "absl/strings/string_view.h"

namespace google::protobuf {
class Message;
}  // namespace google::protobuf

namespace calib::server {

// The classes of strings and their limits, bytes (of UTF-8, not characters).
inline constexpr std::size_t kIdMaxBytes = 128;               // ids, names, page tokens
inline constexpr std::size_t kLabelMaxBytes = 256;            // display names, labels
inline constexpr std::size_t kTextMaxBytes = 4 * 1024;        // free text (notes, messages)
inline constexpr std::size_t kModelTextMaxBytes = 64 * 1024;  // a robot model file
// A URDF document: real ones carry meshes' names, inertias and comments (UR's ~30 KiB).
inline constexpr std::size_t kUrdfTextMaxBytes = 1024 * 1024;
// Server-written text echoed in list items, cut there (convert.h) so that every item has
// a known largest size: a job's error message (kTextMaxBytes), a capture's rejection reason.
inline constexpr std::size_t kReasonMaxBytes = 1024;
// Values of a repeated field: parameter names (12 links x 5 + 3 tool = 63 parameters),
// joint angles (a model has at most 12 joints), explicit pose id lists of a split.
inline constexpr int kParameterNamesMaxCount = 64;
inline constexpr int kJointsMaxCount = 12;
inline constexpr int kPoseIdsMaxCount = 1024;
// Markers of a measured capture and marker offsets of a calibration (at most 16 markers).
inline constexpr int kMarkersMaxCount = 16;
// Targets of one Compensate request (each two damped Newton solves of well under 1 ms).
inline constexpr int kCompensationTargetsMaxCount = 4096;

struct FieldLimit {
  // Largest value of a string / bytes field (each value of a repeated one), bytes;
  // 0 = no length limit here (scan data, bounded by the upload assembler).
  std::size_t max_bytes = 0;
  // Most values of a repeated field (ignored for a singular field).
  int max_count = 0;
  // What the field holds, for the message: "an id", "a display name".
  absl::string_view what;
};

// Limits by the field's full name ("calib.v1.CreateSessionRequest.display_name").
using FieldLimits = absl::flat_hash_map<std::string, FieldLimit>;

// The limits of every string, bytes and repeated field of the calib.v1 requests.
const FieldLimits& RequestFieldLimits();

// A string / bytes field missing from the table is held to kIdMaxBytes and a repeated one
// to kDefaultMaxCount values (the strict default; tests check the table is complete).
inline constexpr int kDefaultMaxCount = 64;

// OK when every set string / bytes value of `message` (recursively) is within its limit
// in `limits` and every repeated field has at most its number of values; otherwise
// InvalidArgument naming the first bad field's path (rooted at the message's type name),
// its size and its limit. The value itself is never quoted.
absl::Status CheckFieldLimits(const google::protobuf::Message& message, const FieldLimits& limits);

// CheckFieldLimits with RequestFieldLimits(): call it before anything else reads a request.
absl::Status CheckRequestLimits(const google::protobuf::Message& request);

}  // namespace calib::server

#endif  // CALIB_SERVER_STRING_LIMITS_H_
