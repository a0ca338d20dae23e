// Private: the YAML text of the files calib::kinematics writes (model files, D-H tables).
#ifndef CALIB_KINEMATICS_SRC_YAML_TEXT_H_
#define CALIB_KINEMATICS_SRC_YAML_TEXT_H_

#include <Eigen/Core>
#include <string>

namespace calib::kinematics::internal {

// `text` as a YAML double-quoted scalar: quotes and backslashes escaped, control
// characters as \xNN; other bytes (UTF-8, or whatever a name held) as they are, so a YAML
// reader gives back the same bytes.
std::string YamlQuoted(const std::string& text);

// `v` as a YAML flow sequence "[x, y, z]" of round-trip decimals.
std::string YamlVector(const Eigen::Vector3d& v);

}  // namespace calib::kinematics::internal

#endif  // CALIB_KINEMATICS_SRC_YAML_TEXT_H_
