// Fuzz target: robot model files (YAML with CALIB_FUZZ_YAML=1, else JSON). A model that
// parses must survive a round trip through its own writer.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "calib/kinematics/model_file.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
#if CALIB_FUZZ_YAML
  auto model = calib::kinematics::ParseModelYaml(text);
  if (model.ok() &&
      !calib::kinematics::ParseModelYaml(calib::kinematics::ModelToYaml(*model)).ok()) {
    std::abort();
  }
#else
  auto model = calib::kinematics::ParseModelJson(text);
  if (model.ok() &&
      !calib::kinematics::ParseModelJson(calib::kinematics::ModelToJson(*model)).ok()) {
    std::abort();
  }
#endif
  return 0;
}
