#include "server/robot_registry.h"

#include <cstddef>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

#include "absl/strings/ascii.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "calib/base/status_macros.h"
#include "calib/base/text.h"
#include "calib/kinematics/model_file.h"
#include "calib/kinematics/presets.h"
#include "calib/urdf/urdf_import.h"
#include "server/string_limits.h"

namespace calib::server {

absl::StatusOr<kinematics::RobotModel> ParseModelText(const std::string& text) {
  const std::string trimmed(absl::StripAsciiWhitespace(text));
  if (trimmed.empty()) {
    return absl::InvalidArgumentError(
        "model_text is empty: pass the text of a robot model file (YAML or JSON)");
  }
  return trimmed.front() == '{' ? kinematics::ParseModelJson(trimmed)
                                : kinematics::ParseModelYaml(trimmed);
}

absl::StatusOr<kinematics::RobotModel> ParseModelText(const std::string& text,
                                                      const std::string& what) {
  absl::StatusOr<kinematics::RobotModel> m = ParseModelText(text);
  if (!m.ok()) {
    return absl::Status(m.status().code(), absl::StrCat(what, ": ", m.status().message()));
  }
  return m;
}

namespace {

bool IsPreset(const std::string& name) {
  for (const std::string& p : kinematics::PresetNames()) {
    if (p == name) return true;
  }
  return false;
}

}  // namespace

absl::StatusOr<RegisteredModel> RobotRegistry::Get(const std::string& name) const {
  if (IsPreset(name)) {
    ASSIGN_OR_RETURN(kinematics::RobotModel m, kinematics::Preset(name));
    return RegisteredModel{std::move(m), true, "built-in preset"};
  }
  absl::StatusOr<storage::RobotRecord> r = store_->GetRobot(name);
  if (absl::IsNotFound(r.status())) {
    std::vector<std::string> known = kinematics::PresetNames();
    absl::StatusOr<std::vector<storage::RobotRecord>> custom = store_->ListRobots();
    if (custom.ok()) {
      for (const storage::RobotRecord& c : *custom) known.push_back(c.name);
    }
    // A short message whatever the number of models (it travels in gRPC metadata).
    constexpr std::size_t kNamed = 8;
    const std::size_t more = known.size() > kNamed ? known.size() - kNamed : 0;
    known.resize(known.size() - more);
    for (std::string& k : known) k = base::QuoteForMessage(k);
    return absl::NotFoundError(absl::StrCat(
        "unknown robot model '", base::QuoteForMessage(name), "' (known: ",
        absl::StrJoin(known, ", "), more > 0 ? absl::StrCat(" and ", more, " more") : "",
        "; ListRobotModels lists them); register one with CreateRobotModel"));
  }
  RETURN_IF_ERROR(r);
  absl::StatusOr<kinematics::RobotModel> m = ParseModelText(r->model_text);
  if (!m.ok()) {
    return absl::DataLossError(absl::StrCat("stored robot model '", base::QuoteForMessage(name),
                                            "' no longer parses: ", m.status().message()));
  }
  m->name = name;
  return RegisteredModel{*std::move(m), false, r->description};
}

absl::StatusOr<std::vector<RegisteredModel>> RobotRegistry::List() const {
  std::vector<RegisteredModel> out;
  for (const std::string& p : kinematics::PresetNames()) {
    ASSIGN_OR_RETURN(out.emplace_back(), Get(p));
  }
  ASSIGN_OR_RETURN(const std::vector<storage::RobotRecord> custom, store_->ListRobots());
  for (const storage::RobotRecord& c : custom) {
    ASSIGN_OR_RETURN(out.emplace_back(), Get(c.name));
  }
  return out;
}

absl::StatusOr<RegisteredModel> RobotRegistry::Create(const std::string& name,
                                                      const std::string& model_text) const {
  ASSIGN_OR_RETURN(kinematics::RobotModel m, ParseModelText(model_text));
  return Register(name, std::move(m));
}

absl::StatusOr<RegisteredModel> RobotRegistry::CreateFromUrdf(const std::string& name,
                                                              const std::string& urdf_text,
                                                              const std::string& base_link,
                                                              const std::string& tip_link) const {
  if (absl::StripAsciiWhitespace(urdf_text).empty()) {
    return absl::InvalidArgumentError("urdf_text is empty: pass the text of a URDF file");
  }
  ASSIGN_OR_RETURN(kinematics::RobotModel m, urdf::ModelFromUrdf(urdf_text, base_link, tip_link));
  return Register(name, std::move(m),
                  "custom model (URDF " + base::QuoteForMessage(base_link) + " -> " +
                      base::QuoteForMessage(tip_link) + ")");
}

absl::StatusOr<RegisteredModel> RobotRegistry::Register(const std::string& name,
                                                        kinematics::RobotModel m,
                                                        const std::string& description) const {
  if (!name.empty()) m.name = name;
  if (m.name.empty()) {
    return absl::InvalidArgumentError(
        "the robot model has no name: set 'name' in the request or in the model file");
  }
  if (m.name.size() > kIdMaxBytes) {
    return absl::InvalidArgumentError(
        absl::StrCat("robot model name '", base::QuoteForMessage(m.name), "' is ", m.name.size(),
                     " bytes, over its limit of ", kIdMaxBytes, " bytes: choose a shorter name"));
  }
  for (char ch : m.name) {
    if (!(absl::ascii_isalnum(static_cast<unsigned char>(ch)) || ch == '-' || ch == '_' ||
          ch == '.')) {
      return absl::InvalidArgumentError(
          absl::StrCat("robot model name '", base::QuoteForMessage(m.name),
                       "' may only hold letters, digits, '-', '_', '.'"));
    }
  }
  RETURN_IF_ERROR(m.Validate());
  if (IsPreset(m.name)) {
    return absl::AlreadyExistsError(
        absl::StrCat("'", base::QuoteForMessage(m.name),
                     "' is a built-in preset: register the model under another name"));
  }
  std::lock_guard<std::mutex> lock(create_mu_);
  ASSIGN_OR_RETURN(const std::vector<storage::RobotRecord> custom, store_->ListRobots());
  if (custom.size() >= static_cast<std::size_t>(kMaxCustomRobotModels)) {
    return absl::ResourceExhaustedError(
        absl::StrCat("calibd holds ", custom.size(), " custom robot models, its limit is ",
                     kMaxCustomRobotModels, ": reuse a registered model (ListRobotModels)"));
  }
  storage::RobotRecord rec;
  rec.name = m.name;
  rec.model_text = kinematics::ModelToYaml(m);
  rec.description = description;
  RETURN_IF_ERROR(store_->CreateRobot(rec));
  return RegisteredModel{std::move(m), false, rec.description};
}

}  // namespace calib::server
