// Conversions between the store's records, the libraries' types and calib.v1 messages.
#ifndef CALIB_SERVER_CONVERT_H_
#define CALIB_SERVER_CONVERT_H_

#include <cstdint>
#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "calib/calibration/options.h"
#include "calib/calibration/result.h"
#include "calib/feature/apex.h"
#include "calib/kinematics/robot_model.h"
#include "calib/storage/store.h"
#include "calib/v1/capture.pb.h"
#include "calib/v1/common.pb.h"
#include "calib/v1/job.pb.h"
#include "calib/v1/robot.pb.h"
#include "calib/v1/session.pb.h"

namespace calib::server {

// A vector in mm (or deg) as a calib.v1.Vec3, and back.
void Vec3ToProto(const Eigen::Vector3d& v, calib::v1::Vec3* out);
Eigen::Vector3d Vec3FromProto(const calib::v1::Vec3& v);

// Error statistics (count, max / mean abs, RMS in mm) as a calib.v1.ErrorStats.
void ErrorStatsToProto(const calibration::ErrorStats& stats, calib::v1::ErrorStats* out);

// A job's error field: the status code (google.rpc.Code numbering, the same as absl's)
// and message.
void ToErrorStatus(const absl::Status& status, calib::v1::ErrorStatus* out);

void SetTimestamp(int64_t unix_ms, google::protobuf::Timestamp* out);

void SessionToProto(const storage::SessionRecord& record, calib::v1::Session* out);
void CaptureToProto(const storage::CaptureRecord& record, calib::v1::Capture* out);
void FeatureToProto(const feature::ApexResult& result, double estimate_ms,
                    calib::v1::FeatureResult* out);
void ModelToProto(const kinematics::RobotModel& model, bool builtin, const std::string& description,
                  calib::v1::RobotModel* out);

// The request's options and split as the library's options. InvalidArgument for enum
// values out of range; the library's Validate() is applied too.
absl::StatusOr<calibration::CalibrationOptions> OptionsFromProto(
    const calib::v1::SubmitCalibrationRequest& request);

void ResultToProto(const calibration::CalibrationResult& result, calib::v1::CalibrationResult* out);

// Job record (+ result when given) as the API's Job.
void JobToProto(const storage::JobRecord& record, const calib::v1::CalibrationResult* result,
                calib::v1::Job* out);

}  // namespace calib::server

#endif  // CALIB_SERVER_CONVERT_H_
