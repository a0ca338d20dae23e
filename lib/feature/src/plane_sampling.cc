#include "plane_sampling.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>

#include "absl/container/flat_hash_map.h"
#include "calib/base/units.h"
#include "plane_fit.h"

namespace calib::feature::internal {

using Eigen::Vector3d;

std::vector<PlaneSample> PaperSamples(const std::vector<Vector3d>& pts, const VoxelGrid& grid,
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

std::vector<PlaneSample> PatchSamples(const std::vector<Vector3d>& pts, const VoxelGrid& grid,
                                      const Vector3d& viewpoint, const ApexOptions& o,
                                      std::mt19937_64& rng, PlaneClusterer* clusterer) {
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

}  // namespace calib::feature::internal
