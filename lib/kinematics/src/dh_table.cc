#include "calib/kinematics/dh_table.h"

#include <string>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "calib/base/file.h"
#include "calib/base/status_macros.h"
#include "calib/base/text.h"
#include "yaml_text.h"

namespace calib::kinematics {
namespace {}  // namespace

std::string DhTableYaml(const RobotModel& model) {
  std::string out = absl::StrCat(
      "# D-H table (Hayati): T_i = Rot_z(theta_offset_i [+ q_i if revolute]) Trans_z(d_i [+ q_i "
      "if prismatic]) Trans_x(a_i) Rot_x(alpha_i) Rot_y(beta_i)\n",
      "robot: ", internal::YamlQuoted(model.name), "\nconvention: hayati-dh\n",
      "base_xyz_mm: ", internal::YamlVector(model.base_xyz_mm),
      "\nbase_rpy_deg: ", internal::YamlVector(model.base_rpy_deg),
      "\ntool_mm: ", internal::YamlVector(model.tool_mm), "\njoints:\n");
  for (int i = 0; i < model.num_joints(); ++i) {
    const Link& l = model.links[static_cast<size_t>(i)];
    absl::StrAppend(&out, "  - {joint: ", i + 1, ", joint_type: ", JointTypeName(l.joint_type),
                    ", a_mm: ", base::RoundTripDecimal(l.a_mm),
                    ", alpha_deg: ", base::RoundTripDecimal(l.alpha_deg),
                    ", d_mm: ", base::RoundTripDecimal(l.d_mm),
                    ", theta_offset_deg: ", base::RoundTripDecimal(l.theta_offset_deg),
                    ", beta_deg: ", base::RoundTripDecimal(l.beta_deg), ", joint_min_",
                    l.joint_unit(), ": ", base::RoundTripDecimal(l.joint_min()), ", joint_max_",
                    l.joint_unit(), ": ", base::RoundTripDecimal(l.joint_max()), "}\n");
  }
  return out;
}

std::string DhTableCsv(const RobotModel& model) {
  std::string out =
      "joint,joint_type,a_mm,alpha_deg,d_mm,theta_offset_deg,beta_deg,joint_min_deg,"
      "joint_max_deg,joint_min_mm,joint_max_mm\n";
  for (int i = 0; i < model.num_joints(); ++i) {
    const Link& l = model.links[static_cast<size_t>(i)];
    const std::string limits = l.prismatic()
                                   ? absl::StrCat(",,", base::RoundTripDecimal(l.joint_min_mm), ",",
                                                  base::RoundTripDecimal(l.joint_max_mm))
                                   : absl::StrCat(base::RoundTripDecimal(l.joint_min_deg), ",",
                                                  base::RoundTripDecimal(l.joint_max_deg), ",,");
    absl::StrAppend(&out, i + 1, ",", JointTypeName(l.joint_type), ",",
                    base::RoundTripDecimal(l.a_mm), ",", base::RoundTripDecimal(l.alpha_deg), ",",
                    base::RoundTripDecimal(l.d_mm), ",", base::RoundTripDecimal(l.theta_offset_deg),
                    ",", base::RoundTripDecimal(l.beta_deg), ",", limits, "\n");
  }
  return out;
}

absl::Status SaveDhTable(const std::string& path, const RobotModel& model) {
  ASSIGN_OR_RETURN(const bool yaml, internal::IsYamlPath(path, ".csv", "D-H table file"));
  return base::WriteStringToFile(path, yaml ? DhTableYaml(model) : DhTableCsv(model));
}

}  // namespace calib::kinematics
