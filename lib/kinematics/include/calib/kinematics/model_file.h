// calib::kinematics model files: any serial arm as YAML or JSON (docs/kinematics.md).
//
//     name: my-arm
//     convention: hayati-dh      # optional; the only one supported
//     links:                     # one entry per joint, base to flange
//       - {a_mm: 0, alpha_deg: -90, d_mm: 169.2, theta_offset_deg: 0, beta_deg: 0,
//          joint_min_deg: -360, joint_max_deg: 360}
//       - ...
//     tool_mm: [0, 0, -88]       # the apex in the flange frame
//
// JSON uses the same keys. Missing link fields default to 0 (limits to +-360); unknown
// keys are errors (a typo must not silently give a zero). Every parse error is
// InvalidArgument naming the line (YAML) or the field path ("links[2].d_mm"). Nothing
// throws.
#ifndef CALIB_KINEMATICS_MODEL_FILE_H_
#define CALIB_KINEMATICS_MODEL_FILE_H_

#include <string>
#include <string_view>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "calib/kinematics/robot_model.h"

namespace calib::kinematics {

absl::StatusOr<RobotModel> ParseModelYaml(std::string_view text);
absl::StatusOr<RobotModel> ParseModelJson(std::string_view text);
// By extension: .yaml/.yml -> YAML, .json -> JSON. NotFound if the file is missing.
absl::StatusOr<RobotModel> LoadModelFile(const std::string& path);
// A preset name ("rb5-850") or a model file path.
absl::StatusOr<RobotModel> LoadModel(const std::string& preset_or_path);

// Serialisation (round-trips exactly: values printed with 17 significant digits).
std::string ModelToYaml(const RobotModel& model);
std::string ModelToJson(const RobotModel& model);
absl::Status SaveModelFile(const std::string& path, const RobotModel& model);

}  // namespace calib::kinematics

#endif  // CALIB_KINEMATICS_MODEL_FILE_H_
