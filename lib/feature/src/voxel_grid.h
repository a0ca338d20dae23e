// VoxelGrid: radius queries over a small point set (the hypothesis subsample).
#ifndef CALIB_FEATURE_SRC_VOXEL_GRID_H_
#define CALIB_FEATURE_SRC_VOXEL_GRID_H_

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <utility>
#include <vector>

#include "absl/container/flat_hash_map.h"

namespace calib::feature::internal {

// Neighbourhood search over a point set with cubic cells of side `cell_mm`. When the
// bounding box has few enough cells (at most max(4 n, 2^20)) the cells are a dense array
// built by counting sort (O(n)); otherwise (stray points metres away) a hash of the
// occupied cells. Cell coordinates are clamped to +-2^20, so any finite input is safe.
//
// The grid keeps a reference to `points`: they must outlive it and not change.
class VoxelGrid {
 public:
  VoxelGrid(const std::vector<Eigen::Vector3d>& points, double cell_mm);

  // Indices of the points within `radius_mm` (at most the cell size) of `centre`, into
  // `out` (cleared first), in cell order.
  void Radius(const Eigen::Vector3d& centre, double radius_mm,
              std::vector<std::uint32_t>* out) const;

 private:
  using CellCoords = std::array<std::int64_t, 3>;

  CellCoords Cell(const Eigen::Vector3d& p) const;
  std::uint64_t DenseIndex(const CellCoords& c) const;
  static std::uint64_t SparseKey(const CellCoords& c);

  const std::vector<Eigen::Vector3d>& points_;
  double inv_cell_;
  Eigen::Vector3d lo_;
  bool dense_ = false;
  CellCoords dims_ = {0, 0, 0};
  std::vector<std::uint32_t> start_;  // dense: cell c holds order_[start_[c], start_[c+1])
  std::vector<std::uint32_t> order_;
  absl::flat_hash_map<std::uint64_t, std::pair<std::uint32_t, std::uint32_t>> cells_;
};

}  // namespace calib::feature::internal

#endif  // CALIB_FEATURE_SRC_VOXEL_GRID_H_
