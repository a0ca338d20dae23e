// The D-optimal pair design (lib/planning/src/design.h) against brute force: every subset
// of a small random design space, its log det computed here from the pair rows.
#include "design.h"

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <vector>

namespace calib::planning::internal {
namespace {

// `f` candidates: apexes in a 600 mm cube, 3 x m Jacobians with standard normal entries.
DesignSpace RandomSpace(int f, int m, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-300, 300);
  std::normal_distribution<double> g(0, 1);
  DesignSpace s;
  for (int i = 0; i < f; ++i) {
    s.apex_mm.emplace_back(u(rng), u(rng), u(rng));
    Eigen::MatrixXd j(3, m);
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < m; ++c) j(r, c) = g(rng);
    }
    s.jacobian.push_back(j);
  }
  return s;
}

// log det(sum over pairs of r r^T + eps I), the rows written out from design.h's definition
// r_ab = J_a^T u - J_b^T u, u = unit(p_a - p_b).
double IndependentLogDet(const DesignSpace& s, const std::vector<int>& set) {
  const int m = s.dim();
  Eigen::MatrixXd info = kDesignEps * Eigen::MatrixXd::Identity(m, m);
  for (size_t i = 0; i < set.size(); ++i) {
    for (size_t j = i + 1; j < set.size(); ++j) {
      const int a = set[i], b = set[j];
      const Eigen::Vector3d u = (s.apex_mm[a] - s.apex_mm[b]).normalized();
      const Eigen::VectorXd r = s.jacobian[a].transpose() * u - s.jacobian[b].transpose() * u;
      info += r * r.transpose();
    }
  }
  return 2 *
         Eigen::LLT<Eigen::MatrixXd>(info).matrixL().toDenseMatrix().diagonal().array().log().sum();
}

// The best log det over all k-subsets of 0..f-1.
double BruteForceBest(const DesignSpace& s, int k) {
  const int f = s.size();
  std::vector<bool> pick(static_cast<size_t>(f), false);
  std::fill(pick.begin(), pick.begin() + k, true);
  double best = -std::numeric_limits<double>::infinity();
  do {
    std::vector<int> set;
    for (int i = 0; i < f; ++i) {
      if (pick[static_cast<size_t>(i)]) set.push_back(i);
    }
    best = std::max(best, IndependentLogDet(s, set));
  } while (std::prev_permutation(pick.begin(), pick.end()));
  return best;
}

// The exchange passes never lose against the greedy start, never beat the true optimum,
// and do improve on the greedy start where it is not optimal (a local search that does
// nothing would pass the first two checks only).
TEST(DOptimalDesign, ExchangeImprovesTheGreedyStartUpToTheOptimum) {
  const int f = 10, k = 4, m = 4;
  int improved = 0, optimal = 0;
  for (std::uint64_t seed = 1; seed <= 30; ++seed) {
    SCOPED_TRACE(seed);
    const DesignSpace s = RandomSpace(f, m, seed);
    const std::vector<int> greedy = DOptimalDesign(s, k, 0, seed);
    const std::vector<int> exchanged = DOptimalDesign(s, k, 10, seed);
    ASSERT_EQ(exchanged.size(), static_cast<size_t>(k));
    std::vector<int> sorted = exchanged;
    std::sort(sorted.begin(), sorted.end());
    EXPECT_EQ(std::adjacent_find(sorted.begin(), sorted.end()), sorted.end());  // distinct
    const double g = IndependentLogDet(s, greedy);
    const double x = IndependentLogDet(s, exchanged);
    const double best = BruteForceBest(s, k);
    EXPECT_GE(x, g - 1e-9);
    EXPECT_LE(x, best + 1e-9);
    if (x > g + 1e-6) ++improved;
    if (x > best - 1e-9) ++optimal;
  }
  // Measured: the exchange improves 19 (gcc -O3) / 17 (clang -O1, ASan) of the 30 greedy
  // starts and reaches the optimum in 20 / 17 (a local search: not always; the search path
  // depends on rounding, so the bounds leave room).
  EXPECT_GE(improved, 10);
  EXPECT_GE(optimal, 12);
}

}  // namespace
}  // namespace calib::planning::internal
