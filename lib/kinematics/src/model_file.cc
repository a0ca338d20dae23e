#include "calib/kinematics/model_file.h"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "calib/base/file.h"
#include "calib/base/status_macros.h"
#include "calib/base/text.h"
#include "calib/kinematics/presets.h"
#include "yaml_text.h"

namespace calib::kinematics {
namespace {

constexpr const char* kLinkKeys[] = {
    "a_mm",       "alpha_deg",     "d_mm",          "theta_offset_deg", "beta_deg",
    "joint_type", "joint_min_deg", "joint_max_deg", "joint_min_mm",     "joint_max_mm"};
constexpr const char* kTopKeys = "name, convention, links, tool_mm, base_xyz_mm, base_rpy_deg";

double* LinkField(Link& l, std::string_view key) {
  if (key == "a_mm") return &l.a_mm;
  if (key == "alpha_deg") return &l.alpha_deg;
  if (key == "d_mm") return &l.d_mm;
  if (key == "theta_offset_deg") return &l.theta_offset_deg;
  if (key == "beta_deg") return &l.beta_deg;
  if (key == "joint_min_deg") return &l.joint_min_deg;
  if (key == "joint_max_deg") return &l.joint_max_deg;
  if (key == "joint_min_mm") return &l.joint_min_mm;
  if (key == "joint_max_mm") return &l.joint_max_mm;
  return nullptr;
}

// The model's vector field named `key` (tool_mm, base_xyz_mm, base_rpy_deg), or null, and
// what its value must look like.
Eigen::Vector3d* VectorField(RobotModel& m, std::string_view key) {
  if (key == "tool_mm") return &m.tool_mm;
  if (key == "base_xyz_mm") return &m.base_xyz_mm;
  if (key == "base_rpy_deg") return &m.base_rpy_deg;
  return nullptr;
}
const char* VectorExpected(std::string_view key) {
  return key == "base_rpy_deg" ? ": expected [roll, pitch, yaw] in deg"
                               : ": expected [x, y, z] in mm";
}

std::string KnownLinkKeys() {
  std::string s;
  for (const char* k : kLinkKeys) absl::StrAppend(&s, s.empty() ? "" : ", ", k);
  return s;
}

absl::Status SetJointType(Link& l, std::string_view value, const std::string& where) {
  if (value == "revolute") {
    l.joint_type = JointType::kRevolute;
  } else if (value == "prismatic") {
    l.joint_type = JointType::kPrismatic;
  } else {
    return absl::InvalidArgumentError(
        absl::StrCat(where, ": joint_type '", std::string(value),
                     "' is not supported (use revolute or prismatic)"));
  }
  return absl::OkStatus();
}

// Limits in the other joint type's unit are a mistake (degrees given for a prismatic
// joint would silently become millimetres otherwise).
absl::Status CheckLimitKeys(const Link& l, bool has_deg, bool has_mm, const std::string& lp) {
  if (l.prismatic() && has_deg) {
    return absl::InvalidArgumentError(absl::StrCat(
        lp, ": a prismatic joint's limits are joint_min_mm / joint_max_mm, not *_deg"));
  }
  if (!l.prismatic() && has_mm) {
    return absl::InvalidArgumentError(
        absl::StrCat(lp,
                     ": joint_min_mm / joint_max_mm are for prismatic joints (set joint_type: "
                     "prismatic); a revolute joint's limits are joint_min_deg / joint_max_deg"));
  }
  return absl::OkStatus();
}

bool IsDegLimit(std::string_view k) { return k == "joint_min_deg" || k == "joint_max_deg"; }
bool IsMmLimit(std::string_view k) { return k == "joint_min_mm" || k == "joint_max_mm"; }

absl::Status Finish(RobotModel& model) {
  if (auto s = model.Validate(); !s.ok()) {
    return absl::InvalidArgumentError(absl::StrCat("invalid robot model: ", s.message()));
  }
  return absl::OkStatus();
}

// ---------------------------------------------------------------------------- YAML

std::string Where(const YAML::Node& node) {
  const YAML::Mark m = node.Mark();
  if (m.line < 0) return "";
  return absl::StrFormat(" (line %d)", m.line + 1);
}

absl::StatusOr<double> YamlNumber(const YAML::Node& node, const std::string& path) {
  if (!node.IsScalar()) {
    return absl::InvalidArgumentError(absl::StrCat(path, Where(node), ": expected a number"));
  }
  double v = 0;
  if (!YAML::convert<double>::decode(node, v) || !std::isfinite(v)) {
    return absl::InvalidArgumentError(
        absl::StrCat(path, Where(node), ": '", node.Scalar(), "' is not a finite number"));
  }
  return v;
}

absl::StatusOr<RobotModel> ParseYamlNode(const YAML::Node& root) {
  if (!root.IsMap()) {
    return absl::InvalidArgumentError(absl::StrCat("robot model", Where(root),
                                                   ": the document must be a map with keys "
                                                   "name, links, tool_mm"));
  }
  RobotModel model;
  bool have_links = false;
  for (const auto& kv : root) {
    const std::string key = kv.first.as<std::string>("");
    const YAML::Node& v = kv.second;
    if (key == "name") {
      if (!v.IsScalar()) {
        return absl::InvalidArgumentError(absl::StrCat("name", Where(v), ": expected a string"));
      }
      model.name = v.Scalar();
    } else if (key == "convention") {
      if (!v.IsScalar() || v.Scalar() != "hayati-dh") {
        return absl::InvalidArgumentError(
            absl::StrCat("convention", Where(v),
                         ": only 'hayati-dh' is supported (Rot_z Trans_z Trans_x "
                         "Rot_x Rot_y; standard D-H when every beta is 0)"));
      }
    } else if (key == "links") {
      if (!v.IsSequence()) {
        return absl::InvalidArgumentError(
            absl::StrCat("links", Where(v), ": expected a list of links"));
      }
      have_links = true;
      for (size_t i = 0; i < v.size(); ++i) {
        const YAML::Node& ln = v[i];
        const std::string lp = absl::StrCat("links[", i, "]");
        if (!ln.IsMap()) {
          return absl::InvalidArgumentError(absl::StrCat(lp, Where(ln), ": expected a map"));
        }
        Link link;
        bool has_deg = false, has_mm = false;
        for (const auto& f : ln) {
          const std::string fk = f.first.as<std::string>("");
          has_deg |= IsDegLimit(fk);
          has_mm |= IsMmLimit(fk);
          if (fk == "joint_type") {
            if (!f.second.IsScalar()) {
              return absl::InvalidArgumentError(
                  absl::StrCat(lp, ".joint_type", Where(f.second), ": expected a string"));
            }
            RETURN_IF_ERROR(SetJointType(link, f.second.Scalar(),
                                         absl::StrCat(lp, ".joint_type", Where(f.second))));
            continue;
          }
          double* field = LinkField(link, fk);
          if (field == nullptr) {
            return absl::InvalidArgumentError(absl::StrCat(lp, Where(f.first), ": unknown key '",
                                                           fk, "' (known: ", KnownLinkKeys(), ")"));
          }
          ASSIGN_OR_RETURN(*field, YamlNumber(f.second, absl::StrCat(lp, ".", fk)));
        }
        RETURN_IF_ERROR(CheckLimitKeys(link, has_deg, has_mm, absl::StrCat(lp, Where(ln))));
        model.links.push_back(link);
      }
    } else if (Eigen::Vector3d* target = VectorField(model, key)) {
      if (!v.IsSequence() || v.size() != 3) {
        return absl::InvalidArgumentError(absl::StrCat(key, Where(v), VectorExpected(key)));
      }
      for (int k = 0; k < 3; ++k) {
        ASSIGN_OR_RETURN((*target)[k],
                         YamlNumber(v[static_cast<size_t>(k)], absl::StrCat(key, "[", k, "]")));
      }
    } else {
      return absl::InvalidArgumentError(
          absl::StrCat("unknown key '", key, "'", Where(kv.first), " (known: ", kTopKeys, ")"));
    }
  }
  if (!have_links) return absl::InvalidArgumentError("robot model: missing 'links'");
  RETURN_IF_ERROR(Finish(model));
  return model;
}

// ---------------------------------------------------------------------------- JSON

absl::StatusOr<double> JsonNumber(const nlohmann::json& v, const std::string& path) {
  if (!v.is_number()) {
    return absl::InvalidArgumentError(absl::StrCat(path, ": expected a number, got ", v.dump()));
  }
  const double d = v.get<double>();
  if (!std::isfinite(d)) return absl::InvalidArgumentError(absl::StrCat(path, ": not finite"));
  return d;
}

absl::StatusOr<RobotModel> ParseJsonValue(const nlohmann::json& root) {
  if (!root.is_object()) {
    return absl::InvalidArgumentError(
        "robot model: the document must be an object with keys name, links, tool_mm");
  }
  RobotModel model;
  bool have_links = false;
  for (auto it = root.begin(); it != root.end(); ++it) {
    const std::string& key = it.key();
    const nlohmann::json& v = it.value();
    if (key == "name") {
      if (!v.is_string()) return absl::InvalidArgumentError("name: expected a string");
      model.name = v.get<std::string>();
    } else if (key == "convention") {
      if (!v.is_string() || v.get<std::string>() != "hayati-dh") {
        return absl::InvalidArgumentError("convention: only 'hayati-dh' is supported");
      }
    } else if (key == "links") {
      if (!v.is_array()) return absl::InvalidArgumentError("links: expected an array of links");
      have_links = true;
      for (size_t i = 0; i < v.size(); ++i) {
        const std::string lp = absl::StrCat("links[", i, "]");
        if (!v[i].is_object()) return absl::InvalidArgumentError(lp + ": expected an object");
        Link link;
        bool has_deg = false, has_mm = false;
        for (auto f = v[i].begin(); f != v[i].end(); ++f) {
          has_deg |= IsDegLimit(f.key());
          has_mm |= IsMmLimit(f.key());
          if (f.key() == "joint_type") {
            if (!f.value().is_string()) {
              return absl::InvalidArgumentError(lp + ".joint_type: expected a string");
            }
            RETURN_IF_ERROR(SetJointType(link, f.value().get<std::string>(), lp + ".joint_type"));
            continue;
          }
          double* field = LinkField(link, f.key());
          if (field == nullptr) {
            return absl::InvalidArgumentError(
                absl::StrCat(lp, ": unknown key '", f.key(), "' (known: ", KnownLinkKeys(), ")"));
          }
          ASSIGN_OR_RETURN(*field, JsonNumber(f.value(), absl::StrCat(lp, ".", f.key())));
        }
        RETURN_IF_ERROR(CheckLimitKeys(link, has_deg, has_mm, lp));
        model.links.push_back(link);
      }
    } else if (Eigen::Vector3d* target = VectorField(model, key)) {
      if (!v.is_array() || v.size() != 3) {
        return absl::InvalidArgumentError(absl::StrCat(key, VectorExpected(key)));
      }
      for (int k = 0; k < 3; ++k) {
        ASSIGN_OR_RETURN((*target)[k],
                         JsonNumber(v[static_cast<size_t>(k)], absl::StrCat(key, "[", k, "]")));
      }
    } else {
      return absl::InvalidArgumentError(
          absl::StrCat("unknown key '", key, "' (known: ", kTopKeys, ")"));
    }
  }
  if (!have_links) return absl::InvalidArgumentError("robot model: missing 'links'");
  RETURN_IF_ERROR(Finish(model));
  return model;
}

}  // namespace

absl::StatusOr<RobotModel> ParseModelYaml(std::string_view text) {
  try {
    const YAML::Node root = YAML::Load(std::string(text));
    return ParseYamlNode(root);
  } catch (const YAML::Exception& e) {
    return absl::InvalidArgumentError(absl::StrFormat("robot model YAML, line %d column %d: %s",
                                                      e.mark.line + 1, e.mark.column + 1, e.msg));
  } catch (const std::exception& e) {
    return absl::InvalidArgumentError(absl::StrCat("robot model YAML: ", e.what()));
  }
}

absl::StatusOr<RobotModel> ParseModelJson(std::string_view text) {
  try {
    const nlohmann::json root = nlohmann::json::parse(text.begin(), text.end());
    return ParseJsonValue(root);
  } catch (const nlohmann::json::parse_error& e) {
    // Convert the byte offset to a line number.
    size_t line = 1;
    for (size_t i = 0; i < e.byte && i < text.size(); ++i) line += text[i] == '\n';
    return absl::InvalidArgumentError(
        absl::StrCat("robot model JSON, line ", line, ": ", e.what()));
  } catch (const std::exception& e) {
    return absl::InvalidArgumentError(absl::StrCat("robot model JSON: ", e.what()));
  }
}

absl::StatusOr<RobotModel> LoadModelFile(const std::string& path) {
  ASSIGN_OR_RETURN(const std::string text, base::ReadFileToString(path, "robot model file"));
  ASSIGN_OR_RETURN(const bool yaml, internal::IsYamlPath(path, ".json", "robot model file"));
  absl::StatusOr<RobotModel> m = yaml ? ParseModelYaml(text) : ParseModelJson(text);
  if (!m.ok())
    return absl::Status(m.status().code(), absl::StrCat(path, ": ", m.status().message()));
  return m;
}

absl::StatusOr<RobotModel> LoadModel(const std::string& preset_or_path) {
  auto p = Preset(preset_or_path);
  if (p.ok()) return p;
  std::ifstream probe(preset_or_path);
  if (!probe) {
    return absl::NotFoundError(absl::StrCat("'", preset_or_path, "' is neither a robot preset (",
                                            p.status().message(), ") nor a readable model file"));
  }
  return LoadModelFile(preset_or_path);
}

std::string ModelToYaml(const RobotModel& model) {
  std::string out =
      absl::StrCat("name: ", internal::YamlQuoted(model.name), "\nconvention: hayati-dh\nlinks:\n");
  for (const Link& l : model.links) {
    absl::StrAppend(&out, "  - {a_mm: ", base::RoundTripDecimal(l.a_mm),
                    ", alpha_deg: ", base::RoundTripDecimal(l.alpha_deg),
                    ", d_mm: ", base::RoundTripDecimal(l.d_mm),
                    ", theta_offset_deg: ", base::RoundTripDecimal(l.theta_offset_deg),
                    ", beta_deg: ", base::RoundTripDecimal(l.beta_deg));
    // Revolute links are written as before prismatic joints existed (older readers).
    if (l.prismatic()) {
      absl::StrAppend(
          &out, ", joint_type: prismatic, joint_min_mm: ", base::RoundTripDecimal(l.joint_min_mm),
          ", joint_max_mm: ", base::RoundTripDecimal(l.joint_max_mm), "}\n");
    } else {
      absl::StrAppend(&out, ", joint_min_deg: ", base::RoundTripDecimal(l.joint_min_deg),
                      ", joint_max_deg: ", base::RoundTripDecimal(l.joint_max_deg), "}\n");
    }
  }
  auto vec = [](const Eigen::Vector3d& v) { return internal::YamlVector(v) + "\n"; };
  absl::StrAppend(&out, "tool_mm: ", vec(model.tool_mm));
  if (model.has_base()) {
    absl::StrAppend(&out, "base_xyz_mm: ", vec(model.base_xyz_mm),
                    "base_rpy_deg: ", vec(model.base_rpy_deg));
  }
  return out;
}

std::string ModelToJson(const RobotModel& model) {
  nlohmann::json j;
  j["name"] = model.name;
  j["convention"] = "hayati-dh";
  j["links"] = nlohmann::json::array();
  for (const Link& l : model.links) {
    nlohmann::json lj = {{"a_mm", l.a_mm},
                         {"alpha_deg", l.alpha_deg},
                         {"d_mm", l.d_mm},
                         {"theta_offset_deg", l.theta_offset_deg},
                         {"beta_deg", l.beta_deg}};
    if (l.prismatic()) {
      lj["joint_type"] = "prismatic";
      lj["joint_min_mm"] = l.joint_min_mm;
      lj["joint_max_mm"] = l.joint_max_mm;
    } else {
      lj["joint_min_deg"] = l.joint_min_deg;
      lj["joint_max_deg"] = l.joint_max_deg;
    }
    j["links"].push_back(lj);
  }
  j["tool_mm"] = {model.tool_mm.x(), model.tool_mm.y(), model.tool_mm.z()};
  if (model.has_base()) {
    j["base_xyz_mm"] = {model.base_xyz_mm.x(), model.base_xyz_mm.y(), model.base_xyz_mm.z()};
    j["base_rpy_deg"] = {model.base_rpy_deg.x(), model.base_rpy_deg.y(), model.base_rpy_deg.z()};
  }
  // A name that is not valid UTF-8 (a YAML file may hold any bytes) is written with
  // U+FFFD in place of the bad bytes instead of throwing.
  return j.dump(2, ' ', false, nlohmann::json::error_handler_t::replace);
}

absl::Status SaveModelFile(const std::string& path, const RobotModel& model) {
  ASSIGN_OR_RETURN(const bool yaml, internal::IsYamlPath(path, ".json", "robot model file"));
  return base::WriteStringToFile(path, yaml ? ModelToYaml(model) : ModelToJson(model));
}

}  // namespace calib::kinematics
