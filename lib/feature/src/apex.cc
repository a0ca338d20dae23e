// Apex estimation: see apex.h for the contract and docs/feature.md for the design.
//
// Structure:
//   1. validate, subsample, centre (hypothesis work in double, centred coordinates)
//   2. plane samples: 4-point sets (kPaper) or trimmed-PCA patches (kRefined)
//   3. incremental plane clustering (the paper's three tests)
//   4. perpendicular, convex triples of groups near each other -> candidate corners
//   5. kPaper: Eq. 2 on the group planes. kRefined: full-cloud inlier re-selection and
//      rigid-jig Gauss-Newton fit on per-face moments, repeated with a narrowing band.
//   6. quality gates.
#include "calib/feature/apex.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "absl/container/flat_hash_map.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"

namespace calib::feature {
namespace {

using Eigen::Matrix3d;
using Eigen::Matrix4d;
using Eigen::Vector3d;
using Eigen::Vector4d;

constexpr double kDegToRad = std::numbers::pi / 180.0;
constexpr double kRadToDeg = 180.0 / std::numbers::pi;

std::string Vec(const Vector3d& v) {
  return absl::StrFormat("(%.3f, %.3f, %.3f)", v.x(), v.y(), v.z());
}

// ---------------------------------------------------------------------------------------
// Voxel-grid neighbourhood search over a (small) point set. Cells of side `cell_mm`; a
// dense cell array (counting sort, O(n)) when the bounding box has few enough cells, else
// a hash of the occupied cells.
// ---------------------------------------------------------------------------------------
class Grid {
 public:
  Grid(const std::vector<Vector3d>& points, double cell_mm)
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

  // Indices of the points within `radius` (<= cell size) of `centre`, into `out`.
  void Radius(const Vector3d& centre, double radius, std::vector<std::uint32_t>* out) const {
    out->clear();
    const double r2 = radius * radius;
    const std::array<std::int64_t, 3> c = Cell(centre);
    for (std::int64_t dx = -1; dx <= 1; ++dx) {
      for (std::int64_t dy = -1; dy <= 1; ++dy) {
        for (std::int64_t dz = -1; dz <= 1; ++dz) {
          const std::array<std::int64_t, 3> cc = {c[0] + dx, c[1] + dy, c[2] + dz};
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

 private:
  static constexpr std::int64_t kHalfRange = 1 << 20;

  // Cell coordinates relative to the bounding box's corner, clamped to the key range.
  std::array<std::int64_t, 3> Cell(const Vector3d& p) const {
    std::array<std::int64_t, 3> c;
    for (int k = 0; k < 3; ++k) {
      const double v = std::floor((p[k] - lo_[k]) * inv_cell_);
      c[k] = static_cast<std::int64_t>(
          std::clamp(v, -static_cast<double>(kHalfRange) + 2, static_cast<double>(kHalfRange) - 2));
    }
    return c;
  }
  std::uint64_t DenseIndex(const std::array<std::int64_t, 3>& c) const {
    return static_cast<std::uint64_t>((c[2] * dims_[1] + c[1]) * dims_[0] + c[0]);
  }
  static std::uint64_t SparseKey(const std::array<std::int64_t, 3>& c) {
    return (static_cast<std::uint64_t>(c[0] + kHalfRange) << 42) |
           (static_cast<std::uint64_t>(c[1] + kHalfRange) << 21) |
           static_cast<std::uint64_t>(c[2] + kHalfRange);
  }

  const std::vector<Vector3d>& points_;
  double inv_cell_;
  Vector3d lo_;
  bool dense_ = false;
  std::array<std::int64_t, 3> dims_ = {0, 0, 0};
  std::vector<std::uint32_t> start_;  // dense: cell c holds order_[start_[c], start_[c+1])
  std::vector<std::uint32_t> order_;
  absl::flat_hash_map<std::uint64_t, std::pair<std::uint32_t, std::uint32_t>> cells_;
};

// ---------------------------------------------------------------------------------------
// Small PCA helpers.
// ---------------------------------------------------------------------------------------
struct Pca {
  Vector3d mean = Vector3d::Zero();
  Vector3d normal = Vector3d::UnitZ();      // eigenvector of the smallest eigenvalue
  Vector3d eigenvalues = Vector3d::Zero();  // ascending
};

template <typename Range>
Pca FitPca(const std::vector<Vector3d>& pts, const Range& idx) {
  Pca out;
  const double n = static_cast<double>(idx.size());
  for (const auto i : idx) out.mean += pts[i];
  out.mean /= n;
  Matrix3d cov = Matrix3d::Zero();
  for (const auto i : idx) {
    const Vector3d d = pts[i] - out.mean;
    cov.noalias() += d * d.transpose();
  }
  cov /= n;
  Eigen::SelfAdjointEigenSolver<Matrix3d> es;
  es.computeDirect(cov);
  out.eigenvalues = es.eigenvalues().cwiseMax(0.0);
  out.normal = es.eigenvectors().col(0).normalized();
  return out;
}

// Keeps at most `cap` of the indices, evenly spaced (deterministic).
void Thin(std::vector<std::uint32_t>* idx, std::size_t cap) {
  if (idx->size() <= cap) return;
  const double step = static_cast<double>(idx->size()) / static_cast<double>(cap);
  for (std::size_t k = 0; k < cap; ++k) {
    (*idx)[k] = (*idx)[static_cast<std::size_t>(static_cast<double>(k) * step)];
  }
  idx->resize(cap);
}

// Orients n towards the viewpoint as seen from point p.
Vector3d TowardsViewpoint(const Vector3d& n, const Vector3d& p, const Vector3d& viewpoint) {
  return n.dot(viewpoint - p) >= 0.0 ? n : Vector3d(-n);
}

// ---------------------------------------------------------------------------------------
// Plane samples and clustering.
// ---------------------------------------------------------------------------------------
struct PlaneSample {
  Vector3d centroid;
  Vector3d normal;                      // unit, towards the viewpoint
  std::array<std::uint32_t, 4> points;  // kPaper: the 4 sampled points
};

struct PlaneGroup {
  Vector3d centroid_sum = Vector3d::Zero();
  Vector3d normal_sum = Vector3d::Zero();
  Vector3d centroid = Vector3d::Zero();
  Vector3d normal = Vector3d::UnitZ();
  int support = 0;
  std::vector<std::uint32_t> members;  // sample indices
};

// Incremental plane clustering (paper 2.2): each sample joins the first group that passes
// the parallel, in-plane and height tests; founds a new group if it passes the first two
// for no group; is dropped if it fails only the height test.
class Clusterer {
 public:
  explicit Clusterer(const ApexOptions& o)
      : cos_p_(std::cos(o.parallel_deg * kDegToRad)),
        sin_band_(std::sin(o.in_plane_band_deg * kDegToRad)),
        max_height_(o.max_height_mm) {}

  void Add(const PlaneSample& smp, std::uint32_t index) {
    bool passed_12 = false;
    for (PlaneGroup& g : groups_) {
      // 1. parallel.
      if (std::abs(smp.normal.dot(g.normal)) < cos_p_) continue;
      // 2. in the plane: v = (c_s - c_g)/|c_s - c_g| at 90 +- band from both normals.
      const Vector3d d = smp.centroid - g.centroid;
      const double dist = d.norm();
      if (dist > 1e-9) {
        const Vector3d v = d / dist;
        if (std::abs(v.dot(smp.normal)) > sin_band_ || std::abs(v.dot(g.normal)) > sin_band_) {
          continue;
        }
      }
      passed_12 = true;
      // 3. height (Eq. 1).
      if (std::abs(g.normal.dot(d)) > max_height_) continue;
      // Join: running means.
      g.centroid_sum += smp.centroid;
      g.normal_sum += smp.normal.dot(g.normal) >= 0.0 ? smp.normal : Vector3d(-smp.normal);
      ++g.support;
      g.centroid = g.centroid_sum / g.support;
      g.normal = g.normal_sum.normalized();
      g.members.push_back(index);
      return;
    }
    if (passed_12) return;  // failed only the height test: dropped
    PlaneGroup g;
    g.centroid_sum = g.centroid = smp.centroid;
    g.normal_sum = g.normal = smp.normal;
    g.support = 1;
    g.members.push_back(index);
    groups_.push_back(std::move(g));
  }

  const std::vector<PlaneGroup>& groups() const { return groups_; }

 private:
  double cos_p_;
  double sin_band_;
  double max_height_;
  std::vector<PlaneGroup> groups_;
};

// kPaper stage 1: 4-point local sample sets with the paper's three filters.
std::vector<PlaneSample> PaperSamples(const std::vector<Vector3d>& pts, const Grid& grid,
                                      const Vector3d& viewpoint, const ApexOptions& o,
                                      std::mt19937_64& rng) {
  const double cos_n = std::cos(o.normal_agreement_deg * kDegToRad);
  const double cos_t = std::cos(o.triangle_agreement_deg * kDegToRad);
  std::vector<PlaneSample> samples;
  samples.reserve(static_cast<std::size_t>(o.num_samples));
  std::vector<std::uint32_t> nbrs;
  std::vector<std::uint32_t> normal_nbrs;
  // Per-point normals are computed on demand for sampled points only, and cached.
  absl::flat_hash_map<std::uint32_t, Vector3d> normal_cache;
  auto point_normal = [&](std::uint32_t i, Vector3d* n) -> bool {
    const auto it = normal_cache.find(i);
    if (it != normal_cache.end()) {
      *n = it->second;
      return n->squaredNorm() > 0.0;
    }
    grid.Radius(pts[i], o.normal_radius_mm, &normal_nbrs);
    Vector3d result = Vector3d::Zero();
    if (static_cast<int>(normal_nbrs.size()) >= o.min_neighbours) {
      Thin(&normal_nbrs, 96);
      const Pca pca = FitPca(pts, normal_nbrs);
      result = TowardsViewpoint(pca.normal, pts[i], viewpoint);
    }
    normal_cache[i] = result;
    *n = result;
    return result.squaredNorm() > 0.0;
  };

  for (int s = 0; s < o.num_samples; ++s) {
    const auto seed = static_cast<std::uint32_t>(rng() % pts.size());
    grid.Radius(pts[seed], o.sample_radius_mm, &nbrs);
    if (static_cast<int>(nbrs.size()) < std::max(4, o.min_neighbours)) continue;
    // Seed + 3 distinct random neighbours (other than the seed).
    std::array<std::uint32_t, 4> set = {seed, seed, seed, seed};
    int have = 1;
    for (int tries = 0; have < 4 && tries < 32; ++tries) {
      const std::uint32_t cand = nbrs[rng() % nbrs.size()];
      if (std::find(set.begin(), set.begin() + have, cand) != set.begin() + have) continue;
      set[static_cast<std::size_t>(have++)] = cand;
    }
    if (have < 4) continue;
    // Filter 1: spread.
    Vector3d c = Vector3d::Zero();
    for (const auto i : set) c += pts[i];
    c /= 4.0;
    bool ok = true;
    for (const auto i : set) {
      const double r = (pts[i] - c).norm();
      if (r < o.spread_min_mm || r > o.spread_max_mm) ok = false;
    }
    if (!ok) continue;
    // Filter 2: normal agreement.
    std::array<Vector3d, 4> n;
    for (int k = 0; k < 4 && ok; ++k) ok = point_normal(set[static_cast<std::size_t>(k)], &n[k]);
    if (!ok) continue;
    for (int a = 0; a < 4 && ok; ++a) {
      for (int b = a + 1; b < 4 && ok; ++b) {
        if (std::abs(n[a].dot(n[b])) < cos_n) ok = false;
      }
    }
    if (!ok) continue;
    Vector3d n_mean = (n[0] + n[1] + n[2] + n[3]).normalized();
    // Filter 3: coplanarity of the 4 triangles.
    Vector3d tri_sum = Vector3d::Zero();
    for (int skip = 0; skip < 4 && ok; ++skip) {
      std::array<Vector3d, 3> t;
      int m = 0;
      for (int k = 0; k < 4; ++k) {
        if (k != skip) t[m++] = pts[set[static_cast<std::size_t>(k)]];
      }
      Vector3d tn = (t[1] - t[0]).cross(t[2] - t[0]);
      const double len = tn.norm();
      if (len < 1e-12) {
        ok = false;
        break;
      }
      tn /= len;
      if (tn.dot(n_mean) < 0.0) tn = -tn;
      if (tn.dot(n_mean) < cos_t) ok = false;
      tri_sum += tn;
    }
    if (!ok) continue;
    samples.push_back(PlaneSample{c, tri_sum.normalized(), set});
  }
  return samples;
}

// kRefined stage 1: planar patches (seed + neighbours), trimmed PCA.
//
// Patches are clustered as they are drawn. Once a plane group is saturated (4x the
// minimum support), seeds lying on its plane are skipped without being counted, so a large
// plane (a wall, the flange) does not use up the patch budget of a small jig face.
std::vector<PlaneSample> PatchSamples(const std::vector<Vector3d>& pts, const Grid& grid,
                                      const Vector3d& viewpoint, const ApexOptions& o,
                                      std::mt19937_64& rng, Clusterer* clusterer) {
  std::vector<PlaneSample> samples;
  samples.reserve(static_cast<std::size_t>(o.num_patches));
  std::vector<std::uint32_t> nbrs;
  std::vector<std::uint32_t> kept;
  std::vector<double> resid;
  const double max_flat2 = o.patch_max_flatness * o.patch_max_flatness;
  const int saturated = 4 * o.min_group_support;
  const long max_draws = 20L * o.num_patches;
  int drawn = 0;
  int explained_in_a_row = 0;
  for (long draw = 0; draw < max_draws && drawn < o.num_patches; ++draw) {
    const auto seed = static_cast<std::uint32_t>(rng() % pts.size());
    bool explained = false;
    for (const PlaneGroup& g : clusterer->groups()) {
      if (g.support >= saturated &&
          std::abs(g.normal.dot(pts[seed] - g.centroid)) <= o.max_height_mm) {
        explained = true;
        break;
      }
    }
    if (explained) {
      // Almost every point lies on a saturated plane: nothing left to discover.
      if (++explained_in_a_row >= 1000) break;
      continue;
    }
    explained_in_a_row = 0;
    ++drawn;
    grid.Radius(pts[seed], o.sample_radius_mm, &nbrs);
    if (static_cast<int>(nbrs.size()) < o.min_neighbours) continue;
    Thin(&nbrs, 64);
    Pca pca = FitPca(pts, nbrs);
    // Trim: drop points far from the first plane (outliers, the other face at an edge),
    // using a robust scale of the residuals, then refit.
    resid.resize(nbrs.size());
    for (std::size_t k = 0; k < nbrs.size(); ++k) {
      resid[k] = std::abs(pca.normal.dot(pts[nbrs[k]] - pca.mean));
    }
    std::vector<double> sorted = resid;
    std::nth_element(sorted.begin(), sorted.begin() + static_cast<long>(sorted.size() / 2),
                     sorted.end());
    const double mad = sorted[sorted.size() / 2];
    const double cut = std::max(3.0 * 1.4826 * mad, 1e-6);
    kept.clear();
    for (std::size_t k = 0; k < nbrs.size(); ++k) {
      if (resid[k] <= cut) kept.push_back(nbrs[k]);
    }
    if (static_cast<int>(kept.size()) < o.min_neighbours) continue;
    pca = FitPca(pts, kept);
    if (pca.eigenvalues[1] <= 0.0 || pca.eigenvalues[0] > max_flat2 * pca.eigenvalues[1]) {
      continue;
    }
    samples.push_back(PlaneSample{pca.mean, TowardsViewpoint(pca.normal, pca.mean, viewpoint), {}});
    clusterer->Add(samples.back(), static_cast<std::uint32_t>(samples.size() - 1));
  }
  return samples;
}

// ---------------------------------------------------------------------------------------
// Candidate corners.
// ---------------------------------------------------------------------------------------
struct Corner {
  Vector3d apex;              // centred frame
  std::array<int, 3> groups;  // group indices, ordered so that [-n0 -n1 -n2] is proper
  int support = 0;
};

// Solves Eq. 2 for three planes (normal, point on plane).
bool IntersectPlanes(const std::array<Vector3d, 3>& n, const std::array<Vector3d, 3>& p,
                     Vector3d* apex) {
  Matrix3d a;
  Vector3d b;
  for (int k = 0; k < 3; ++k) {
    a.row(k) = n[static_cast<std::size_t>(k)].transpose();
    b[k] = n[static_cast<std::size_t>(k)].dot(p[static_cast<std::size_t>(k)]);
  }
  const Eigen::FullPivLU<Matrix3d> lu(a);
  if (!lu.isInvertible()) return false;
  *apex = lu.solve(b);
  return apex->allFinite();
}

// Finds the convex trirectangular corners among the groups, best support first, merged
// when closer than half a leg.
std::vector<Corner> FindCorners(const std::vector<PlaneGroup>& groups,
                                const std::vector<int>& candidates, const ApexOptions& o) {
  const double sin_perp = std::sin(o.perpendicular_deg * kDegToRad);
  const double leg = o.jig.leg_length_mm;
  const double slack = std::max(o.edge_margin_mm, 0.05 * leg);
  std::vector<Corner> corners;
  const std::size_t m = candidates.size();
  for (std::size_t a = 0; a < m; ++a) {
    for (std::size_t b = a + 1; b < m; ++b) {
      const PlaneGroup& ga = groups[static_cast<std::size_t>(candidates[a])];
      const PlaneGroup& gb = groups[static_cast<std::size_t>(candidates[b])];
      if (std::abs(ga.normal.dot(gb.normal)) > sin_perp) continue;
      for (std::size_t c = b + 1; c < m; ++c) {
        const PlaneGroup& gc = groups[static_cast<std::size_t>(candidates[c])];
        if (std::abs(ga.normal.dot(gc.normal)) > sin_perp ||
            std::abs(gb.normal.dot(gc.normal)) > sin_perp) {
          continue;
        }
        std::array<int, 3> idx = {candidates[a], candidates[b], candidates[c]};
        std::array<Vector3d, 3> n = {ga.normal, gb.normal, gc.normal};
        std::array<Vector3d, 3> p = {ga.centroid, gb.centroid, gc.centroid};
        Matrix3d axes;
        for (int k = 0; k < 3; ++k) axes.col(k) = -n[static_cast<std::size_t>(k)];
        if (axes.determinant() < 0.0) {
          std::swap(idx[1], idx[2]);
          std::swap(n[1], n[2]);
          std::swap(p[1], p[2]);
          axes.col(1).swap(axes.col(2));
        }
        Vector3d apex;
        if (!IntersectPlanes(n, p, &apex)) continue;
        // Near each other and convex: each face's centroid, in jig coordinates, lies
        // inside the face's triangle (positive along the two other axes, within a leg).
        bool ok = true;
        for (int j = 0; j < 3 && ok; ++j) {
          const Vector3d q = axes.transpose() * (p[static_cast<std::size_t>(j)] - apex);
          if (q.norm() > leg + slack) ok = false;
          for (int k = 0; k < 3 && ok; ++k) {
            if (k == j) continue;
            if (q[k] < -slack || q[k] > leg + slack) ok = false;
          }
        }
        if (!ok) continue;
        corners.push_back(Corner{apex, idx, ga.support + gb.support + gc.support});
      }
    }
  }
  std::stable_sort(corners.begin(), corners.end(),
                   [](const Corner& x, const Corner& y) { return x.support > y.support; });
  std::vector<Corner> merged;
  for (const Corner& c : corners) {
    bool dup = false;
    for (const Corner& kept : merged) {
      if ((kept.apex - c.apex).norm() < 0.5 * leg) dup = true;
    }
    if (!dup) merged.push_back(c);
  }
  return merged;
}

// Nearest proper rotation to a 3x3 matrix (SVD projection).
Matrix3d NearestRotation(const Matrix3d& m) {
  const Eigen::JacobiSVD<Matrix3d> svd(m, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Matrix3d d = Matrix3d::Identity();
  if ((svd.matrixU() * svd.matrixV().transpose()).determinant() < 0.0) d(2, 2) = -1.0;
  return svd.matrixU() * d * svd.matrixV().transpose();
}

double ConditionNumber(const std::array<Vector3d, 3>& normals) {
  Matrix3d a;
  for (int k = 0; k < 3; ++k) a.row(k) = normals[static_cast<std::size_t>(k)].transpose();
  const Eigen::JacobiSVD<Matrix3d> svd(a);
  const Vector3d s = svd.singularValues();
  return s[2] > 0.0 ? s[0] / s[2] : std::numeric_limits<double>::infinity();
}

// Fills angles / orthogonality / condition number from the faces' fitted normals.
void FillAngles(ApexResult* r) {
  static constexpr std::array<std::pair<int, int>, 3> kPairs = {{{0, 1}, {1, 2}, {0, 2}}};
  std::array<Vector3d, 3> normals;
  for (int k = 0; k < 3; ++k) {
    normals[static_cast<std::size_t>(k)] = r->faces[static_cast<std::size_t>(k)].normal;
  }
  r->orthogonality_error_deg = 0.0;
  for (std::size_t k = 0; k < 3; ++k) {
    const double c = std::clamp(normals[static_cast<std::size_t>(kPairs[k].first)].dot(
                                    normals[static_cast<std::size_t>(kPairs[k].second)]),
                                -1.0, 1.0);
    r->face_angles_deg[k] = std::acos(c) * kRadToDeg;
    r->orthogonality_error_deg =
        std::max(r->orthogonality_error_deg, std::abs(r->face_angles_deg[k] - 90.0));
  }
  r->condition_number = ConditionNumber(normals);
}

// Renumbers the faces cyclically so that column 0 of the rotation has the largest
// scanner-x component (the canonical order of apex.h).
void Canonicalize(ApexResult* r) {
  int best = 0;
  for (int k = 1; k < 3; ++k) {
    if (r->rotation(0, k) > r->rotation(0, best)) best = k;
  }
  if (best == 0) return;
  Matrix3d rot;
  std::array<FaceFit, 3> faces;
  for (int k = 0; k < 3; ++k) {
    const int from = (k + best) % 3;
    rot.col(k) = r->rotation.col(from);
    faces[static_cast<std::size_t>(k)] = r->faces[static_cast<std::size_t>(from)];
  }
  r->rotation = rot;
  r->faces = faces;
}

// ---------------------------------------------------------------------------------------
// Refinement: rigid-jig fit on per-face moments.
// ---------------------------------------------------------------------------------------

// Sum over a face's points of [y;1][y;1]^T, y in the local frame.
struct FaceMoments {
  Matrix4d m = Matrix4d::Zero();
  std::size_t count() const { return static_cast<std::size_t>(std::llround(m(3, 3))); }
};

Matrix3d Skew(const Vector3d& v) {
  Matrix3d s;
  s << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return s;
}

// Minimises sum_j sum_i (e_j^T R^T (y_i - a))^2 over (a, R) by Gauss-Newton, starting at
// (*a, *r). The cost is v_j^T M_j v_j with v_j = [n_j; -n_j . a], n_j = R e_j.
void RigidFit(const std::array<FaceMoments, 3>& faces, Vector3d* a, Matrix3d* r) {
  for (int iter = 0; iter < 20; ++iter) {
    Eigen::Matrix<double, 6, 6> h = Eigen::Matrix<double, 6, 6>::Zero();
    Eigen::Matrix<double, 6, 1> g = Eigen::Matrix<double, 6, 1>::Zero();
    for (int j = 0; j < 3; ++j) {
      const Vector3d e = Vector3d::Unit(j);
      const Vector3d n = *r * e;
      Vector4d v;
      v << n, -n.dot(*a);
      const Matrix3d dn_dw = -(*r) * Skew(e);
      Eigen::Matrix<double, 4, 6> jac = Eigen::Matrix<double, 4, 6>::Zero();
      jac.block<1, 3>(3, 0) = -n.transpose();
      jac.block<3, 3>(0, 3) = dn_dw;
      jac.block<1, 3>(3, 3) = -a->transpose() * dn_dw;
      const Matrix4d& m = faces[static_cast<std::size_t>(j)].m;
      h.noalias() += jac.transpose() * m * jac;
      g.noalias() += jac.transpose() * m * v;
    }
    const Eigen::Matrix<double, 6, 1> step = h.ldlt().solve(-g);
    if (!step.allFinite()) return;
    *a += step.head<3>();
    const Vector3d w = step.tail<3>();
    if (w.norm() > 0.0) *r = *r * Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix();
    *r = NearestRotation(*r);
    if (step.head<3>().norm() < 1e-10 && w.norm() < 1e-12) break;
  }
}

struct RefineState {
  Vector3d apex_local;  // relative to the local origin
  Matrix3d rotation;
  std::array<double, 3> band;
  std::array<FaceMoments, 3> moments;
  std::array<double, 3> rms;
  int passes = 0;
  std::size_t non_finite = 0;  // non-finite points seen by the last pass
};

// One selection pass over every `stride`-th cloud point: accumulates the per-face moments
// of the points inside each face's band and triangle. Coordinates are taken relative to
// `origin` (a float point near the apex, so the float subtraction is exact or nearly) and only
// points within `reach` of it are looked at further. No allocation: the cloud is read in
// place.
void SelectInliers(const std::vector<Eigen::Vector3f>& cloud, std::size_t stride,
                   const Eigen::Vector3f& origin, float reach, double leg, double margin,
                   RefineState* st) {
  const Matrix3d rt = st->rotation.transpose();
  const Vector3d a = st->apex_local;
  const std::array<double, 3> band = st->band;
  const double limit = leg + margin;
  const float reach2 = reach * reach;
  const double max_band = std::max({band[0], band[1], band[2]});
  // Accumulate the 10 unique entries per face (upper triangle of [y;1][y;1]^T).
  std::array<std::array<double, 10>, 3> acc{};
  const std::size_t n = cloud.size();
  for (std::size_t i = 0; i < n; i += stride) {
    const Eigen::Vector3f pf = cloud[i] - origin;
    if (!(pf.squaredNorm() <= reach2)) {
      if (!pf.allFinite()) ++st->non_finite;
      continue;
    }
    const Vector3d y = pf.cast<double>();
    const Vector3d q = rt * (y - a);
    // Most points within reach are on no face (the flange, outliers): one cheap test.
    if (std::min({std::abs(q[0]), std::abs(q[1]), std::abs(q[2])}) >= max_band) continue;
    int best = -1;
    double best_abs = std::numeric_limits<double>::infinity();
    for (int j = 0; j < 3; ++j) {
      const double aq = std::abs(q[j]);
      if (aq >= band[static_cast<std::size_t>(j)] || aq >= best_abs) continue;
      const int k = (j + 1) % 3;
      const int l = (j + 2) % 3;
      const double bj = band[static_cast<std::size_t>(j)];
      if (q[k] < -bj || q[l] < -bj || q[k] + q[l] > limit) continue;
      best = j;
      best_abs = aq;
    }
    if (best < 0) continue;
    std::array<double, 10>& s = acc[static_cast<std::size_t>(best)];
    s[0] += y.x() * y.x();
    s[1] += y.x() * y.y();
    s[2] += y.x() * y.z();
    s[3] += y.x();
    s[4] += y.y() * y.y();
    s[5] += y.y() * y.z();
    s[6] += y.y();
    s[7] += y.z() * y.z();
    s[8] += y.z();
    s[9] += 1.0;
  }
  for (int j = 0; j < 3; ++j) {
    const std::array<double, 10>& s = acc[static_cast<std::size_t>(j)];
    Matrix4d& m = st->moments[static_cast<std::size_t>(j)].m;
    m << s[0], s[1], s[2], s[3], s[1], s[4], s[5], s[6], s[2], s[5], s[7], s[8], s[3], s[6], s[8],
        s[9];
  }
}

// Face j's plane residual RMS for the rigid pose.
double RigidRms(const FaceMoments& fm, const Vector3d& a, const Matrix3d& r, int j) {
  const double n_pts = fm.m(3, 3);
  if (n_pts <= 0.0) return 0.0;
  const Vector3d n = r.col(j);
  Vector4d v;
  v << n, -n.dot(a);
  return std::sqrt(std::max(0.0, v.dot(fm.m * v)) / n_pts);
}

// Independent PCA plane of a face's moments: outward normal (sign matching `outward`),
// centroid (local frame).
void FreePlane(const FaceMoments& fm, const Vector3d& outward, Vector3d* normal,
               Vector3d* centroid) {
  const double n_pts = fm.m(3, 3);
  const Vector3d mean = fm.m.block<3, 1>(0, 3) / n_pts;
  const Matrix3d cov = fm.m.block<3, 3>(0, 0) / n_pts - mean * mean.transpose();
  const Eigen::SelfAdjointEigenSolver<Matrix3d> es(cov);
  Vector3d n = es.eigenvectors().col(0).normalized();
  if (n.dot(outward) < 0.0) n = -n;
  *normal = n;
  *centroid = mean;
}

absl::Status NonFiniteError(std::size_t count) {
  return absl::InvalidArgumentError(absl::StrCat(
      "the cloud has ", count, count == 1 ? " point" : " points (at least)",
      " with a non-finite (NaN or Inf) coordinate: drop such points first (the scan readers "
      "of calib::cloud do)"));
}

absl::Status CheckGates(const ApexResult& r, const ApexOptions& o) {
  for (int j = 0; j < 3; ++j) {
    const FaceFit& f = r.faces[static_cast<std::size_t>(j)];
    if (f.num_points < o.min_face_points) {
      return absl::FailedPreconditionError(absl::StrCat(
          "face ", j, " of the jig has ", f.num_points, " points, at least ", o.min_face_points,
          " needed (min_face_points): scan the jig so that all three faces are well visible"));
    }
  }
  if (r.orthogonality_error_deg > o.max_orthogonality_error_deg) {
    return absl::FailedPreconditionError(absl::StrFormat(
        "faces not orthogonal within tolerance: face angles %.3f, %.3f, %.3f deg, error "
        "%.3f deg > max_orthogonality_error_deg %.3f; check the jig or the scan",
        r.face_angles_deg[0], r.face_angles_deg[1], r.face_angles_deg[2], r.orthogonality_error_deg,
        o.max_orthogonality_error_deg));
  }
  for (int j = 0; j < 3; ++j) {
    const FaceFit& f = r.faces[static_cast<std::size_t>(j)];
    if (f.rms_residual_mm > o.max_face_rms_mm) {
      return absl::FailedPreconditionError(absl::StrFormat(
          "residual too large: face %d RMS %.4f mm > max_face_rms_mm %.4f mm (%d points); "
          "the face is not flat in the scan (noise, reflections?)",
          j, f.rms_residual_mm, o.max_face_rms_mm, static_cast<int>(f.num_points)));
    }
  }
  return absl::OkStatus();
}

}  // namespace

std::string_view ApexStrategyName(ApexStrategy strategy) {
  switch (strategy) {
    case ApexStrategy::kRefined:
      return "refined";
    case ApexStrategy::kPaper:
      return "paper";
  }
  return "unknown";
}

absl::StatusOr<ApexStrategy> ParseApexStrategy(std::string_view name) {
  if (name == "refined") return ApexStrategy::kRefined;
  if (name == "paper") return ApexStrategy::kPaper;
  return absl::InvalidArgumentError(absl::StrCat("unknown apex strategy \"", std::string(name),
                                                 "\": use \"refined\" or \"paper\""));
}

absl::Status ApexOptions::Validate() const {
  if (absl::Status s = jig.Validate(); !s.ok()) return s;
  if (strategy != ApexStrategy::kRefined && strategy != ApexStrategy::kPaper) {
    return absl::InvalidArgumentError("strategy must be kRefined or kPaper");
  }
  auto positive = [](const char* name, double v, double hi) -> absl::Status {
    if (!(v > 0.0 && v <= hi)) {
      return absl::InvalidArgumentError(
          absl::StrCat("ApexOptions.", name, " must be in (0, ", hi, "], got ", v));
    }
    return absl::OkStatus();
  };
  auto angle = [](const char* name, double v, double hi) -> absl::Status {
    if (!(v > 0.0 && v < hi)) {
      return absl::InvalidArgumentError(
          absl::StrCat("ApexOptions.", name, " must be in (0, ", hi, ") degrees, got ", v));
    }
    return absl::OkStatus();
  };
  const double leg = jig.leg_length_mm;
  for (const absl::Status& s : {
           positive("sample_radius_mm", sample_radius_mm, leg),
           positive("normal_radius_mm", normal_radius_mm, sample_radius_mm),
           positive("spread_min_mm", spread_min_mm, spread_max_mm),
           positive("spread_max_mm", spread_max_mm, 2.0 * sample_radius_mm),
           angle("normal_agreement_deg", normal_agreement_deg, 90.0),
           angle("triangle_agreement_deg", triangle_agreement_deg, 90.0),
           positive("patch_max_flatness", patch_max_flatness, 1.0),
           angle("parallel_deg", parallel_deg, 45.0),
           angle("in_plane_band_deg", in_plane_band_deg, 90.0),
           positive("max_height_mm", max_height_mm, leg),
           angle("perpendicular_deg", perpendicular_deg, 45.0),
           positive("ambiguity_ratio", ambiguity_ratio, 1.0),
           positive("initial_band_mm", initial_band_mm, leg),
           positive("band_sigmas", band_sigmas, 100.0),
           positive("min_band_mm", min_band_mm, initial_band_mm),
           positive("edge_margin_mm", edge_margin_mm, leg),
           positive("convergence_mm", convergence_mm, 1.0),
           positive("max_orthogonality_error_deg", max_orthogonality_error_deg, 45.0),
           positive("max_face_rms_mm", max_face_rms_mm, leg),
       }) {
    if (!s.ok()) return s;
  }
  if (sample_cloud_points < 100) {
    return absl::InvalidArgumentError(absl::StrCat(
        "ApexOptions.sample_cloud_points must be at least 100, got ", sample_cloud_points));
  }
  if (num_samples < 1 || num_samples > 10'000'000) {
    return absl::InvalidArgumentError(
        absl::StrCat("ApexOptions.num_samples must be in [1, 1e7], got ", num_samples));
  }
  if (num_patches < 1 || num_patches > 10'000'000) {
    return absl::InvalidArgumentError(
        absl::StrCat("ApexOptions.num_patches must be in [1, 1e7], got ", num_patches));
  }
  if (min_neighbours < 3 || min_neighbours > 10000) {
    return absl::InvalidArgumentError(
        absl::StrCat("ApexOptions.min_neighbours must be in [3, 10000], got ", min_neighbours));
  }
  if (min_group_support < 1) {
    return absl::InvalidArgumentError(
        absl::StrCat("ApexOptions.min_group_support must be >= 1, got ", min_group_support));
  }
  if (max_refine_iterations < 1 || max_refine_iterations > 100) {
    return absl::InvalidArgumentError(absl::StrCat(
        "ApexOptions.max_refine_iterations must be in [1, 100], got ", max_refine_iterations));
  }
  if (coarse_refine_points < 1000) {
    return absl::InvalidArgumentError(absl::StrCat(
        "ApexOptions.coarse_refine_points must be >= 1000, got ", coarse_refine_points));
  }
  if (min_cloud_points < 10) {
    return absl::InvalidArgumentError(
        absl::StrCat("ApexOptions.min_cloud_points must be >= 10, got ", min_cloud_points));
  }
  if (min_face_points < 3) {
    return absl::InvalidArgumentError(
        absl::StrCat("ApexOptions.min_face_points must be >= 3, got ", min_face_points));
  }
  return absl::OkStatus();
}

absl::StatusOr<ApexResult> EstimateApex(const cloud::PointCloud& cloud,
                                        const ApexOptions& options) {
  if (absl::Status s = options.Validate(); !s.ok()) return s;
  const ApexOptions& o = options;
  const std::size_t n = cloud.size();
  if (n < o.min_cloud_points) {
    return absl::InvalidArgumentError(absl::StrCat("the cloud has ", n, " points, at least ",
                                                   o.min_cloud_points,
                                                   " needed (min_cloud_points)"));
  }
  if (n > std::numeric_limits<std::uint32_t>::max() / 2) {
    return absl::InvalidArgumentError(absl::StrCat("the cloud has ", n, " points, too many"));
  }
  const double leg = o.jig.leg_length_mm;

  // --- 1. Subsample (deterministic), check finiteness, centre. -------------------------
  std::mt19937_64 rng(o.seed);
  std::vector<Vector3d> sub;
  const std::size_t n_sub = std::min(n, o.sample_cloud_points);
  sub.reserve(n_sub);
  if (n_sub == n) {
    for (const Eigen::Vector3f& p : cloud.points) sub.push_back(p.cast<double>());
  } else {
    for (std::size_t k = 0; k < n_sub; ++k) sub.push_back(cloud.points[rng() % n].cast<double>());
  }
  // Non-finite coordinates: checked here on the subsample; kRefined's full-resolution
  // passes see every point, kPaper checks the rest of the cloud explicitly.
  Vector3d centre = Vector3d::Zero();
  for (const Vector3d& p : sub) {
    if (!p.allFinite()) return NonFiniteError(1);
    centre += p;
  }
  if (o.strategy == ApexStrategy::kPaper && n_sub < n) {
    std::size_t bad = 0;
    for (const Eigen::Vector3f& p : cloud.points) bad += p.allFinite() ? 0 : 1;
    if (bad > 0) return NonFiniteError(bad);
  }
  centre /= static_cast<double>(sub.size());
  for (Vector3d& p : sub) p -= centre;
  const Vector3d viewpoint = -centre;  // the scanner origin, in the centred frame

  // --- 2, 3. Samples and plane groups. --------------------------------------------------
  const Grid grid(sub, o.sample_radius_mm);
  Clusterer clusterer(o);
  std::vector<PlaneSample> samples;
  if (o.strategy == ApexStrategy::kPaper) {
    samples = PaperSamples(sub, grid, viewpoint, o, rng);
    for (std::uint32_t s = 0; s < samples.size(); ++s) clusterer.Add(samples[s], s);
  } else {
    samples = PatchSamples(sub, grid, viewpoint, o, rng, &clusterer);
  }
  const std::vector<PlaneGroup>& groups = clusterer.groups();
  std::vector<int> candidates;
  for (std::size_t g = 0; g < groups.size(); ++g) {
    if (groups[g].support >= o.min_group_support) candidates.push_back(static_cast<int>(g));
  }
  std::stable_sort(candidates.begin(), candidates.end(), [&](int x, int y) {
    return groups[static_cast<std::size_t>(x)].support >
           groups[static_cast<std::size_t>(y)].support;
  });
  if (candidates.size() > 40) candidates.resize(40);

  // --- 4. Corners. -----------------------------------------------------------------------
  const std::vector<Corner> corners = FindCorners(groups, candidates, o);
  if (corners.empty()) {
    // Two perpendicular faces near each other: the third face is missing.
    const double sin_perp = std::sin(o.perpendicular_deg * kDegToRad);
    for (std::size_t a = 0; a < candidates.size(); ++a) {
      for (std::size_t b = a + 1; b < candidates.size(); ++b) {
        const PlaneGroup& ga = groups[static_cast<std::size_t>(candidates[a])];
        const PlaneGroup& gb = groups[static_cast<std::size_t>(candidates[b])];
        if (std::abs(ga.normal.dot(gb.normal)) <= sin_perp &&
            (ga.centroid - gb.centroid).norm() <= 1.5 * leg) {
          return absl::FailedPreconditionError(absl::StrFormat(
              "only two perpendicular faces found (near %s mm, %d and %d samples) and no "
              "third face perpendicular to both: all three faces of the jig must be "
              "visible to the scanner",
              Vec(0.5 * (ga.centroid + gb.centroid) + centre), ga.support, gb.support));
        }
      }
    }
    return absl::NotFoundError(absl::StrCat(
        "no cube-corner jig found: ", samples.size(), " planar samples formed ", groups.size(),
        " plane groups, ", candidates.size(), " with at least ", o.min_group_support,
        " samples, and no three of them are mutually perpendicular "
        "(within ",
        o.perpendicular_deg,
        " deg) and meet in a convex corner within the "
        "jig's size (leg ",
        leg, " mm)"));
  }
  if (corners.size() > 1 && static_cast<double>(corners[1].support) >=
                                o.ambiguity_ratio * static_cast<double>(corners[0].support)) {
    return absl::FailedPreconditionError(absl::StrFormat(
        "several candidate corners: %d convex trirectangular corners, the best two at %s mm "
        "(%d samples) and %s mm (%d samples), %.1f mm apart; the scan must contain exactly "
        "one jig (crop it, or lower ambiguity_ratio %.2f to accept the strongest)",
        static_cast<int>(corners.size()), Vec(corners[0].apex + centre), corners[0].support,
        Vec(corners[1].apex + centre), corners[1].support,
        (corners[0].apex - corners[1].apex).norm(), o.ambiguity_ratio));
  }
  const Corner& best = corners[0];

  ApexResult result;
  result.seed = o.seed;
  result.strategy = o.strategy;
  result.points_in = n;

  if (o.strategy == ApexStrategy::kPaper) {
    // --- 5a. The paper: Eq. 2 on the group planes, no refit. ---------------------------
    Matrix3d axes;
    for (int j = 0; j < 3; ++j) {
      const PlaneGroup& g =
          groups[static_cast<std::size_t>(best.groups[static_cast<std::size_t>(j)])];
      axes.col(j) = -g.normal;
      FaceFit& f = result.faces[static_cast<std::size_t>(j)];
      f.normal = g.normal;
      f.centroid_mm = g.centroid + centre;
      double ss = 0.0;
      std::size_t cnt = 0;
      for (const std::uint32_t s : g.members) {
        for (const std::uint32_t i : samples[s].points) {
          const double d = g.normal.dot(sub[i] - g.centroid);
          ss += d * d;
          ++cnt;
        }
      }
      f.num_points = cnt;
      f.rms_residual_mm = cnt > 0 ? std::sqrt(ss / static_cast<double>(cnt)) : 0.0;
      result.points_used += cnt;
    }
    result.apex_mm = best.apex + centre;
    result.rotation = NearestRotation(axes);
    result.refine_iterations = 0;
  } else {
    // --- 5b. Refinement on the full cloud. ---------------------------------------------
    const Vector3d origin = best.apex + centre;  // local frame origin (scanner frame)
    Matrix3d axes;
    for (int j = 0; j < 3; ++j) {
      axes.col(j) =
          -groups[static_cast<std::size_t>(best.groups[static_cast<std::size_t>(j)])].normal;
    }
    RefineState st;
    st.apex_local = Vector3d::Zero();
    st.rotation = NearestRotation(axes);
    st.band = {o.initial_band_mm, o.initial_band_mm, o.initial_band_mm};
    // The local frame is at origin_f (a float, so cloud - origin_f is exact); the
    // hypothesis apex is at origin_rest in it.
    const Eigen::Vector3f origin_f = origin.cast<float>();
    const Vector3d origin_rest = origin - origin_f.cast<double>();
    st.apex_local = origin_rest;
    const auto reach = static_cast<float>(leg + o.edge_margin_mm + 2.0 * o.initial_band_mm);
    // One pass: select, fit, narrow the bands. Returns false when a face lost its points.
    bool converged = false;
    double moved = 0.0;
    auto pass = [&](std::size_t stride) -> bool {
      const Vector3d before = st.apex_local;
      st.non_finite = 0;
      SelectInliers(cloud.points, stride, origin_f, reach, leg, o.edge_margin_mm, &st);
      if (st.non_finite > 0) return false;
      for (int j = 0; j < 3; ++j) {
        if (st.moments[static_cast<std::size_t>(j)].count() < 3) return false;
      }
      RigidFit(st.moments, &st.apex_local, &st.rotation);
      bool band_narrowed = false;
      for (int j = 0; j < 3; ++j) {
        const auto js = static_cast<std::size_t>(j);
        st.rms[js] = RigidRms(st.moments[js], st.apex_local, st.rotation, j);
        const double new_band = std::clamp(o.band_sigmas * st.rms[js], o.min_band_mm, st.band[js]);
        if (new_band < 0.9 * st.band[js]) band_narrowed = true;
        st.band[js] = new_band;
      }
      moved = (st.apex_local - before).norm();
      converged = moved < o.convergence_mm && !band_narrowed;
      return true;
    };
    // Coarse stage on every stride-th point, until stable; then full resolution.
    const std::size_t stride =
        n > o.coarse_refine_points ? n / o.coarse_refine_points : std::size_t{1};
    bool ok = true;
    if (stride > 1) {
      for (int k = 0; k < o.max_refine_iterations && ok; ++k) {
        ok = pass(stride);
        if (converged) break;
      }
    }
    // Full resolution. After a converged coarse stage one pass suffices unless it moved
    // the pose by a noticeable fraction of the band (then the inlier set may change).
    converged = false;
    for (int k = 0; k < o.max_refine_iterations && ok; ++k) {
      ok = pass(1);
      ++st.passes;
      if (converged) break;
      if (stride > 1) {
        const double min_band = *std::min_element(st.band.begin(), st.band.end());
        if (k >= 1 || moved < 0.05 * min_band) break;
      }
    }
    if (st.non_finite > 0) return NonFiniteError(st.non_finite);
    result.refine_iterations = st.passes;
    result.apex_mm = origin_f.cast<double>() + st.apex_local;
    result.rotation = st.rotation;
    for (int j = 0; j < 3; ++j) {
      const FaceMoments& fm = st.moments[static_cast<std::size_t>(j)];
      FaceFit& f = result.faces[static_cast<std::size_t>(j)];
      f.num_points = fm.count();
      result.points_used += f.num_points;
      if (f.num_points >= 3) {
        Vector3d centroid;
        FreePlane(fm, -st.rotation.col(j), &f.normal, &centroid);
        f.centroid_mm = centroid + origin_f.cast<double>();
        f.rms_residual_mm = RigidRms(fm, st.apex_local, st.rotation, j);
      }
    }
  }
  Canonicalize(&result);
  FillAngles(&result);
  if (absl::Status s = CheckGates(result, o); !s.ok()) return s;
  return result;
}

}  // namespace calib::feature
