// calib::calibration JSON serialisation of a result (for the server's store and the CLI).
//
// The document mirrors result.h field by field (snake_case keys, units in the key names:
// "rms_mm"; parameters carry "unit"); the calibrated model is embedded in the model-file
// format of calib/kinematics/model_file.h, so `calibrated_model` can be saved and loaded as
// a robot model file.
#ifndef CALIB_CALIBRATION_RESULT_JSON_H_
#define CALIB_CALIBRATION_RESULT_JSON_H_

#include <string>

#include "calib/calibration/result.h"

namespace calib::calibration {

// Pretty-printed with `indent` spaces (negative: compact, one line).
std::string ToJson(const CalibrationResult& result, int indent = 2);

}  // namespace calib::calibration

#endif  // CALIB_CALIBRATION_RESULT_JSON_H_
