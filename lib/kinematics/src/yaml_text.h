// Private: the YAML text of the files calib::kinematics writes (model files, D-H tables).
#ifndef CALIB_KINEMATICS_SRC_YAML_TEXT_H_
#define CALIB_KINEMATICS_SRC_YAML_TEXT_H_

#include <Eigen/Core>
#include <string>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"

namespace calib::kinematics::internal {

// `text` as a YAML double-quoted scalar: quotes and backslashes escaped, control
// characters as \xNN; other bytes (UTF-8, or whatever a name held) as they are, so a YAML
// reader gives back the same bytes.
std::string YamlQuoted(const std::string& text);

// Whether the file at `path` is YAML by its extension (.yaml / .yml, any case): true, or
// false when it ends with `other_extension` (".json", ".csv"); InvalidArgument "<what>
// '<path>': unknown extension (use .yaml, .yml or <other_extension>)" otherwise.
absl::StatusOr<bool> IsYamlPath(const std::string& path, absl::string_view other_extension,
                                absl::string_view what);

// `v` as a YAML flow sequence "[x, y, z]" of round-trip decimals.
std::string YamlVector(const Eigen::Vector3d& v);

}  // namespace calib::kinematics::internal

#endif  // CALIB_KINEMATICS_SRC_YAML_TEXT_H_
