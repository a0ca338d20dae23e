// Private: train / test splits (options.split) and the k-fold splits of Calibrate.
#ifndef CALIB_CALIBRATION_SRC_SPLIT_H_
#define CALIB_CALIBRATION_SRC_SPLIT_H_

#include <vector>

#include "absl/status/statusor.h"
#include "calib/calibration/calibrate.h"
#include "calib/calibration/options.h"

namespace calib::calibration::internal {

// Indices into the observations. All observations of a pose (its markers) are on the
// same side: a split is of poses.
struct Split {
  int reference = 0;
  std::vector<int> train;  // includes the reference, first
  std::vector<int> test;
};

// The split of SplitOptions (see options.h). InvalidArgument for an unknown pose id or the
// reference pose among the test poses; FailedPrecondition for no observations.
absl::StatusOr<Split> MakeSplit(const std::vector<Observation>& observations,
                                const SplitOptions& options);

// `k` folds of the non-reference poses (all poses but that of observation `reference`,
// shuffled with a generator seeded from `seed`): fold f tests every k-th of them, the others
// train. InvalidArgument when k exceeds the number of non-reference poses.
absl::StatusOr<std::vector<Split>> KFoldSplits(const std::vector<Observation>& observations,
                                               int reference, int k, std::uint64_t seed);

}  // namespace calib::calibration::internal

#endif  // CALIB_CALIBRATION_SRC_SPLIT_H_
