#include "split.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <random>
#include <set>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "calib/base/status_macros.h"

namespace calib::calibration::internal {
namespace {

// Observation index of each pose id.
class IdIndex {
 public:
  explicit IdIndex(const std::vector<Observation>& obs) {
    for (size_t i = 0; i < obs.size(); ++i) index_[obs[i].pose_id] = static_cast<int>(i);
  }
  absl::StatusOr<int> Find(std::int32_t id, const char* field) const {
    auto it = index_.find(id);
    if (it == index_.end()) {
      return absl::InvalidArgumentError(absl::StrCat("split.", field, ": unknown pose id ", id));
    }
    return it->second;
  }
  absl::StatusOr<std::set<int>> FindAll(const std::vector<std::int32_t>& ids,
                                        const char* field) const {
    std::set<int> out;
    for (std::int32_t id : ids) {
      ASSIGN_OR_RETURN(const int i, Find(id, field));
      out.insert(i);
    }
    return out;
  }

 private:
  std::map<std::int32_t, int> index_;
};

absl::StatusOr<Split> ExplicitSplit(const std::vector<Observation>& obs, const SplitOptions& opt,
                                    const IdIndex& index, Split s) {
  ASSIGN_OR_RETURN(std::set<int> train, index.FindAll(opt.train_pose_ids, "train_pose_ids"));
  ASSIGN_OR_RETURN(const std::set<int> test, index.FindAll(opt.test_pose_ids, "test_pose_ids"));
  if (opt.train_pose_ids.empty()) {  // only a test list: the rest trains
    for (int i = 0; i < static_cast<int>(obs.size()); ++i) {
      if (!test.count(i)) train.insert(i);
    }
  }
  // Without an explicit reference: the first training pose in input order.
  if (!opt.reference_pose_id.has_value()) s.reference = *train.begin();
  if (test.count(s.reference)) {
    return absl::InvalidArgumentError(
        absl::StrCat("the reference pose ", obs[static_cast<size_t>(s.reference)].pose_id,
                     " is in split.test_pose_ids; it must be a training pose"));
  }
  train.insert(s.reference);
  s.train.push_back(s.reference);
  for (int i : train) {
    if (i != s.reference) s.train.push_back(i);
  }
  s.test.assign(test.begin(), test.end());
  return s;
}

std::vector<int> Others(int num_observations, int reference) {
  std::vector<int> others;
  for (int i = 0; i < num_observations; ++i) {
    if (i != reference) others.push_back(i);
  }
  return others;
}

}  // namespace

absl::StatusOr<Split> MakeSplit(const std::vector<Observation>& obs, const SplitOptions& opt) {
  const IdIndex index(obs);
  Split s;
  if (obs.empty()) {
    return absl::FailedPreconditionError("no observations: at least 4 poses are needed");
  }
  if (opt.reference_pose_id.has_value()) {
    ASSIGN_OR_RETURN(s.reference, index.Find(*opt.reference_pose_id, "reference_pose_id"));
  }
  if (!opt.train_pose_ids.empty() || !opt.test_pose_ids.empty()) {
    return ExplicitSplit(obs, opt, index, std::move(s));
  }
  const std::vector<int> others = Others(static_cast<int>(obs.size()), s.reference);
  const int n_test =
      static_cast<int>(std::lround(opt.test_fraction * static_cast<double>(others.size())));
  std::mt19937_64 rng(opt.seed);
  std::vector<int> shuffled = others;
  std::shuffle(shuffled.begin(), shuffled.end(), rng);
  const std::set<int> test(shuffled.begin(), shuffled.begin() + n_test);
  s.train.push_back(s.reference);
  for (int i : others) (test.count(i) ? s.test : s.train).push_back(i);
  return s;
}

absl::StatusOr<std::vector<Split>> KFoldSplits(int num_observations, int reference, int k,
                                               std::uint64_t seed) {
  std::vector<int> others = Others(num_observations, reference);
  if (k > static_cast<int>(others.size())) {
    return absl::InvalidArgumentError(
        absl::StrFormat("k_folds %d exceeds the %d non-reference poses", k, others.size()));
  }
  std::mt19937_64 rng(seed ^ 0x9e3779b97f4a7c15ULL);
  std::shuffle(others.begin(), others.end(), rng);
  std::vector<Split> folds(static_cast<size_t>(k));
  for (int f = 0; f < k; ++f) {
    Split& s = folds[static_cast<size_t>(f)];
    s.reference = reference;
    s.train.push_back(reference);
    for (size_t i = 0; i < others.size(); ++i) {
      (static_cast<int>(i % static_cast<size_t>(k)) == f ? s.test : s.train).push_back(others[i]);
    }
    std::sort(s.test.begin(), s.test.end());
    std::sort(s.train.begin() + 1, s.train.end());
  }
  return folds;
}

}  // namespace calib::calibration::internal
