// calib::sim dataset writer: a simulated cell as a dataset directory (calib/dataset/dataset.h)
// plus the simulator's ground truth.
//
//   DIR/poses.csv, DIR/points.csv   the measured apexes and the reported joints
//   DIR/scans/p001.ply ...           the rendered scans (when written)
//   DIR/truth/nominal_model.yaml, true_model.yaml   the two arms (model files)
//   DIR/truth/truth.csv              points.csv format: the true apex and true joints
//   DIR/truth/scanner_from_base.txt  4 x 4, row-major, 17 significant digits
#ifndef CALIB_SIM_DATASET_H_
#define CALIB_SIM_DATASET_H_

#include <string>

#include "absl/status/status.h"
#include "calib/sim/cell.h"

namespace calib::sim {

// Writes the cell: the dataset (scans as scans/<pose id text>.ply when the cell has
// rendered scans and `write_scans`) plus truth/. Errors: calib::dataset::WriteDataset's,
// PermissionDenied when a directory cannot be created, or a scan / model file write error.
absl::Status WriteCellDataset(const std::string& dir, const VirtualCell& cell,
                              bool write_scans = true);

}  // namespace calib::sim

#endif  // CALIB_SIM_DATASET_H_
