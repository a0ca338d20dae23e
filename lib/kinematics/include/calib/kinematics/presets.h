// calib::kinematics built-in robot models.
//
//   "rb5-850"         Rainbow Robotics RB5-850, the paper's Table 2 (method.md 3.2), with
//                     the paper's jig: the TCP row "d = -88.0 mm" is tool_mm = (0, 0, -88)
//                     (a translation along the flange z axis; the paper's row has theta = 0,
//                     a = 0, alpha = 0, so the two are the same transform).
//   "rb5-850-table3"  The paper's identified RB5-850 (its Table 3, method.md 4.1), used as
//                     the "true" robot of the virtual cell. tool_mm = (0, 0, -89.256).
//   "ur5e"            Universal Robots UR5e, standard D-H from UR's published table
//                     (d1 = 162.5, a2 = -425, a3 = -392.2, d4 = 133.3, d5 = 99.7, d6 = 99.6,
//                     alpha1 = alpha4 = 90, alpha5 = -90), tool_mm = (0, 0, 0) (the flange).
//
// Joint limits: +-360 deg for every joint of both arms (the manufacturers' ranges).
#ifndef CALIB_KINEMATICS_PRESETS_H_
#define CALIB_KINEMATICS_PRESETS_H_

#include <string>
#include <string_view>
#include <vector>

#include "absl/status/statusor.h"
#include "calib/kinematics/robot_model.h"

namespace calib::kinematics {

RobotModel Rb5_850();
RobotModel Rb5_850Table3();
RobotModel Ur5e();

// The names above.
std::vector<std::string> PresetNames();
// NotFound "unknown robot preset 'x' (known: rb5-850, rb5-850-table3, ur5e)".
absl::StatusOr<RobotModel> Preset(std::string_view name);

}  // namespace calib::kinematics

#endif  // CALIB_KINEMATICS_PRESETS_H_
