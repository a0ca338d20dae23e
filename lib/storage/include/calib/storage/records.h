// calib::storage records: the plain values a Store keeps (robots, sessions, captures, jobs,
// results) and the page of a listing. No behaviour beyond the job-state helpers; every
// backend stores and returns these fields unchanged.
//
// Times are Unix epoch milliseconds (UTC). Ids are assigned by the store: sessions
// "s-000001", jobs "j-000001". The feature result, the job request and the calibration
// result are opaque bytes to the store (calibd puts serialized calib.v1 messages there), so
// this library does not depend on the API.
#ifndef CALIB_STORAGE_RECORDS_H_
#define CALIB_STORAGE_RECORDS_H_

#include <cstdint>
#include <string>
#include <vector>

namespace calib::storage {

// A custom robot model (the presets live in calib::kinematics).
struct RobotRecord {
  // Unique, non-empty; the key of GetRobot.
  std::string name;
  // The model file text (YAML or JSON), stored verbatim.
  std::string model_text;
  std::string description;
  // 0 on CreateRobot means "now".
  int64_t create_time_ms = 0;
};

// A calibration session: the captures of one arm with one jig.
struct SessionRecord {
  // Assigned by CreateSession ("s-000001", never reused); ignored on input.
  std::string session_id;
  std::string display_name;
  std::string robot_model;       // a preset name or a custom RobotRecord::name; not empty
  int joint_count = 0;           // joints per pose; > 0
  double jig_leg_length_mm = 0;  // leg length of the cube-corner jig
  int64_t create_time_ms = 0;    // assigned by CreateSession
  // Name of the token that created the session (calibd's --auth-tokens); "" when it was
  // created without authentication. Set on create, never changed.
  std::string owner;

  // Filled by reads (ignored on input): all captures, and the accepted ones.
  int capture_count = 0;
  int accepted_capture_count = 0;
};

// Mirrors calib.v1.CaptureSource numbering: a scan, or an apex measured elsewhere.
enum class CaptureSource : int { kScan = 1, kMeasured = 2 };
// Mirrors calib.v1.CaptureState numbering: the outcome of the feature estimation.
enum class CaptureState : int { kAccepted = 1, kRejected = 2 };

// One pose of a session; keyed by (session_id, pose_id).
// A marker measured at a pose besides the tool point (calib.v1.MarkerPoint).
struct MarkerPointRecord {
  int marker = 1;  // >= 1
  double position_mm[3] = {0, 0, 0};
};

struct CaptureRecord {
  std::string session_id;
  // >= 0; unique within the session.
  int pose_id = 0;
  // Joint angles, degrees, stored exactly (a double round-trips bit for bit).
  std::vector<double> joints_deg;
  CaptureSource source = CaptureSource::kScan;
  CaptureState state = CaptureState::kAccepted;
  // Why the estimation rejected the scan (empty when accepted).
  std::string rejection_reason;
  // The jig apex in the scanner frame, millimetres (x, y, z).
  double apex_mm[3] = {0, 0, 0};
  // Opaque bytes (calibd: a serialized calib.v1.FeatureResult).
  std::string feature_data;
  // Points of the uploaded scan (0 for a measured apex).
  int64_t point_count = 0;
  // Assigned by CreateCapture.
  int64_t create_time_ms = 0;
  // Measured captures: the pose's other markers (apex_mm is marker 0), stored exactly;
  // schema version 7 and later (older schemas store none).
  std::vector<MarkerPointRecord> markers;
};

// Mirrors calib.v1.JobState numbering.
enum class JobState : int {
  kQueued = 1,
  kRunning = 2,
  kSucceeded = 3,
  kFailed = 4,
  kCancelled = 5
};

// True for kSucceeded, kFailed and kCancelled (a job in such a state never changes again).
bool IsTerminal(JobState state);
// "QUEUED", "RUNNING", ... ("UNKNOWN" for a value outside the enum), for messages.
const char* JobStateName(JobState state);

// A calibration job of a session and its progress.
struct JobRecord {
  // Assigned by CreateJob ("j-000001", never reused); ignored on input.
  std::string job_id;
  std::string session_id;
  std::string display_name;
  JobState state = JobState::kQueued;
  // Opaque bytes (calibd: a serialized calib.v1.SubmitCalibrationRequest).
  std::string request_data;
  // How the job ended when FAILED or CANCELLED: absl::StatusCode numbering (the same as
  // google.rpc.Code) and the message; 0 and empty otherwise.
  int error_code = 0;
  std::string error_message;

  // Progress of a RUNNING job: solver iteration (of max_iterations), the current RMS
  // distance error in millimetres, and a stage name for humans.
  int iteration = 0;
  int max_iterations = 0;
  double rms_mm = 0;
  std::string stage;

  // How many times the job was started (StartJob), also across restarts.
  int attempt = 0;
  // Accepted captures of the session when the job was submitted.
  int capture_count = 0;
  // Assigned by CreateJob; set by StartJob; set when the job ends (0 until then).
  int64_t create_time_ms = 0;
  int64_t start_time_ms = 0;
  int64_t end_time_ms = 0;
  // Set by RequestCancel; a running job checks it and stops.
  bool cancel_requested = false;
};

// The result of a SUCCEEDED job.
struct ResultRecord {
  std::string job_id;
  // Opaque bytes (calibd: a serialized calib.v1.CalibrationResult), the one copy of the
  // result.
  std::string result_data;
};

// A page of a listing: at most the requested page_size items; `next_page_token` is empty
// on the last page, else it is passed unchanged to get the next page.
template <typename T>
struct Page {
  std::vector<T> items;
  std::string next_page_token;
};

}  // namespace calib::storage

#endif  // CALIB_STORAGE_RECORDS_H_
