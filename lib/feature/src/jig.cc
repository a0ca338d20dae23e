#include "calib/feature/jig.h"

#include "absl/strings/str_cat.h"

namespace calib::feature {

absl::Status CubeCornerJig::Validate() const {
  if (!(leg_length_mm > 1.0 && leg_length_mm < 1000.0)) {
    return absl::InvalidArgumentError(
        absl::StrCat("jig leg_length_mm must be in (1, 1000) mm, got ", leg_length_mm));
  }
  return absl::OkStatus();
}

}  // namespace calib::feature
