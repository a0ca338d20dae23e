// Private: the identifiability analysis (identifiability.h) as used by Calibrate.
#ifndef CALIB_CALIBRATION_SRC_SELECT_H_
#define CALIB_CALIBRATION_SRC_SELECT_H_

#include <Eigen/Core>
#include <vector>

#include "calib/calibration/identifiability.h"
#include "problem.h"

namespace calib::calibration::internal {

// Identifiability at `state` (column-scaled greedy pivoted QR of the problem's Jacobian).
// Returns the free columns (model columns in index order, then the transform columns for
// the position model). `report` may be null.
std::vector<int> SelectParameters(const Problem& problem, const State& state,
                                  const std::vector<bool>& pinned, const std::vector<bool>& freed,
                                  double threshold, IdentifiabilityReport* report);

// The same on a given Jacobian: its first `num_model_columns` columns are the model
// parameters (named as in robot_model.h) and the extra markers' offsets (problem.h), any
// further ones transform columns (kTransformNames), always chosen first. A model column is
// identifiable when the part of its unit-scaled column not explained by the columns chosen before
// it has a norm of at least `threshold`. `what` names the measurements in reasons ("distances").
std::vector<int> SelectColumns(Eigen::MatrixXd jacobian, int num_links, int num_model_columns,
                               const std::vector<bool>& pinned, const std::vector<bool>& freed,
                               double threshold, const char* what, IdentifiabilityReport* report);

}  // namespace calib::calibration::internal

#endif  // CALIB_CALIBRATION_SRC_SELECT_H_
