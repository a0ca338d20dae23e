#include "voxel_grid.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace calib::feature::internal {
namespace {

constexpr std::int64_t kHalfRange = 1 << 20;

}  // namespace

using Eigen::Vector3d;

VoxelGrid::VoxelGrid(const std::vector<Vector3d>& points, double cell_mm)
    : points_(points), inv_cell_(1.0 / cell_mm) {
  lo_ = Vector3d::Constant(std::numeric_limits<double>::infinity());
  Vector3d hi = -lo_;
  for (const Vector3d& p : points) {
    lo_ = lo_.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const Vector3d extent = ((hi - lo_) * inv_cell_).array().floor() + 1.0;
  const double cells = extent.prod();
  const std::size_t n = points.size();
  std::vector<std::uint64_t> keys(n);
  if (cells <= static_cast<double>(std::max<std::size_t>(4 * n, 1 << 20))) {
    dense_ = true;
    for (int k = 0; k < 3; ++k) dims_[k] = static_cast<std::int64_t>(extent[k]);
    const auto num_cells = static_cast<std::size_t>(dims_[0] * dims_[1] * dims_[2]);
    start_.assign(num_cells + 1, 0);
    for (std::size_t i = 0; i < n; ++i) {
      keys[i] = DenseIndex(Cell(points[i]));
      ++start_[keys[i] + 1];
    }
    for (std::size_t c = 0; c < num_cells; ++c) start_[c + 1] += start_[c];
    order_.resize(n);
    std::vector<std::uint32_t> fill(start_.begin(), start_.end() - 1);
    for (std::size_t i = 0; i < n; ++i) order_[fill[keys[i]]++] = static_cast<std::uint32_t>(i);
    return;
  }
  std::vector<std::pair<std::uint64_t, std::uint32_t>> keyed(n);
  for (std::size_t i = 0; i < n; ++i) {
    keyed[i] = {SparseKey(Cell(points[i])), static_cast<std::uint32_t>(i)};
  }
  std::sort(keyed.begin(), keyed.end());
  order_.resize(n);
  std::size_t begin = 0;
  for (std::size_t i = 0; i < n; ++i) {
    order_[i] = keyed[i].second;
    if (i + 1 == n || keyed[i + 1].first != keyed[i].first) {
      cells_[keyed[i].first] = {static_cast<std::uint32_t>(begin),
                                static_cast<std::uint32_t>(i + 1)};
      begin = i + 1;
    }
  }
}

void VoxelGrid::Radius(const Vector3d& centre, double radius_mm,
                       std::vector<std::uint32_t>* out) const {
  out->clear();
  const double r2 = radius_mm * radius_mm;
  const CellCoords c = Cell(centre);
  for (std::int64_t dx = -1; dx <= 1; ++dx) {
    for (std::int64_t dy = -1; dy <= 1; ++dy) {
      for (std::int64_t dz = -1; dz <= 1; ++dz) {
        const CellCoords cc = {c[0] + dx, c[1] + dy, c[2] + dz};
        std::uint32_t begin = 0;
        std::uint32_t end = 0;
        if (dense_) {
          if (cc[0] < 0 || cc[1] < 0 || cc[2] < 0 || cc[0] >= dims_[0] || cc[1] >= dims_[1] ||
              cc[2] >= dims_[2]) {
            continue;
          }
          const std::uint64_t idx = DenseIndex(cc);
          begin = start_[idx];
          end = start_[idx + 1];
        } else {
          const auto it = cells_.find(SparseKey(cc));
          if (it == cells_.end()) continue;
          begin = it->second.first;
          end = it->second.second;
        }
        for (std::uint32_t k = begin; k < end; ++k) {
          const std::uint32_t idx = order_[k];
          if ((points_[idx] - centre).squaredNorm() <= r2) out->push_back(idx);
        }
      }
    }
  }
}

// Cell coordinates relative to the bounding box's corner, clamped to the key range.
VoxelGrid::CellCoords VoxelGrid::Cell(const Vector3d& p) const {
  CellCoords c;
  for (int k = 0; k < 3; ++k) {
    const double v = std::floor((p[k] - lo_[k]) * inv_cell_);
    c[k] = static_cast<std::int64_t>(
        std::clamp(v, -static_cast<double>(kHalfRange) + 2, static_cast<double>(kHalfRange) - 2));
  }
  return c;
}

std::uint64_t VoxelGrid::DenseIndex(const CellCoords& c) const {
  return static_cast<std::uint64_t>((c[2] * dims_[1] + c[1]) * dims_[0] + c[0]);
}

std::uint64_t VoxelGrid::SparseKey(const CellCoords& c) {
  return (static_cast<std::uint64_t>(c[0] + kHalfRange) << 42) |
         (static_cast<std::uint64_t>(c[1] + kHalfRange) << 21) |
         static_cast<std::uint64_t>(c[2] + kHalfRange);
}

}  // namespace calib::feature::internal
