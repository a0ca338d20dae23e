// Robot models known to calibd: the calib::kinematics presets plus the custom models
// registered through RobotService (kept in the store as model file text).
#ifndef CALIB_SERVER_ROBOT_REGISTRY_H_
#define CALIB_SERVER_ROBOT_REGISTRY_H_

#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "calib/kinematics/robot_model.h"
#include "calib/storage/store.h"

namespace calib::server {

struct RegisteredModel {
  kinematics::RobotModel model;
  bool builtin = false;
  std::string description;
};

class RobotRegistry {
 public:
  explicit RobotRegistry(storage::Store* store) : store_(store) {}

  // NotFound naming the known models.
  absl::StatusOr<RegisteredModel> Get(const std::string& name) const;
  // Presets first, then custom models by name.
  absl::StatusOr<std::vector<RegisteredModel>> List() const;
  // Parses `model_text` (YAML, or JSON when it starts with '{'), renames it to `name`
  // when given, validates and stores it. InvalidArgument (parse/validation, empty name),
  // AlreadyExists (name taken, presets included).
  absl::StatusOr<RegisteredModel> Create(const std::string& name,
                                         const std::string& model_text) const;

 private:
  storage::Store* store_;
};

}  // namespace calib::server

#endif  // CALIB_SERVER_ROBOT_REGISTRY_H_
