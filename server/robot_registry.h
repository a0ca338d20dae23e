// Robot models known to calibd: the calib::kinematics presets plus the custom models
// registered through RobotService (kept in the store as model file text).
#ifndef CALIB_SERVER_ROBOT_REGISTRY_H_
#define CALIB_SERVER_ROBOT_REGISTRY_H_

#include <mutex>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "calib/kinematics/robot_model.h"
#include "calib/storage/store.h"

namespace calib::server {

// Most custom models calibd keeps: ListRobotModels (not paginated) answers with all of
// them, and this many of the largest (12 links, 128-byte name) stay far under a default
// client's 4 MiB message limit (docs/server.md, String limits; tests/server/string_limits_test).
inline constexpr int kMaxCustomRobotModels = 256;

// Model file text (YAML, or JSON when it starts with '{') as a model. InvalidArgument when
// empty or when it does not parse (the message names the line or field).
absl::StatusOr<kinematics::RobotModel> ParseModelText(const std::string& text);

// ParseModelText with `what` ("model_text", "the job's calibrated model") before its
// error message.
absl::StatusOr<kinematics::RobotModel> ParseModelText(const std::string& text,
                                                      const std::string& what);

struct RegisteredModel {
  kinematics::RobotModel model;
  bool builtin = false;
  std::string description;
};

class RobotRegistry {
 public:
  explicit RobotRegistry(storage::Store* store) : store_(store) {}

  // NotFound naming (some of) the known models.
  absl::StatusOr<RegisteredModel> Get(const std::string& name) const;
  // Presets first, then custom models by name.
  absl::StatusOr<std::vector<RegisteredModel>> List() const;
  // Parses `model_text` (YAML, or JSON when it starts with '{'), renames it to `name`
  // when given, validates and stores it. InvalidArgument (parse/validation, empty name or
  // one over kIdMaxBytes), AlreadyExists (name taken, presets included), ResourceExhausted
  // (kMaxCustomRobotModels are stored).
  absl::StatusOr<RegisteredModel> Create(const std::string& name,
                                         const std::string& model_text) const;
  // The same for the serial chain base_link -> tip_link of a URDF document (calib::urdf;
  // InvalidArgument naming the link / joint). The name defaults to the URDF's robot name.
  absl::StatusOr<RegisteredModel> CreateFromUrdf(const std::string& name,
                                                 const std::string& urdf_text,
                                                 const std::string& base_link,
                                                 const std::string& tip_link) const;

 private:
  absl::StatusOr<RegisteredModel> Register(const std::string& name, kinematics::RobotModel m,
                                           const std::string& description = "custom model") const;

  storage::Store* store_;
  mutable std::mutex create_mu_;  // the count check and the insert of Create are one step
};

}  // namespace calib::server

#endif  // CALIB_SERVER_ROBOT_REGISTRY_H_
