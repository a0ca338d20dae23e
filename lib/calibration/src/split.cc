#include "split.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <optional>
#include <random>
#include <set>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "calib/base/status_macros.h"

namespace calib::calibration::internal {
namespace {

// The observations of each pose (several when several markers were measured at it), in the
// order of the poses' first observations; a pose id -> its group.
class PoseGroups {
 public:
  explicit PoseGroups(const std::vector<Observation>& obs) {
    for (size_t i = 0; i < obs.size(); ++i) {
      auto [it, added] = index_.emplace(obs[i].pose_id, static_cast<int>(groups_.size()));
      if (added) groups_.emplace_back();
      groups_[static_cast<size_t>(it->second)].push_back(static_cast<int>(i));
    }
    group_of_.resize(obs.size());
    for (size_t g = 0; g < groups_.size(); ++g) {
      for (int i : groups_[g]) group_of_[static_cast<size_t>(i)] = static_cast<int>(g);
    }
  }
  int size() const { return static_cast<int>(groups_.size()); }
  const std::vector<int>& members(int g) const { return groups_[static_cast<size_t>(g)]; }
  int group_of(int observation) const { return group_of_[static_cast<size_t>(observation)]; }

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
      ASSIGN_OR_RETURN(const int g, Find(id, field));
      out.insert(g);
    }
    return out;
  }

  // The split of groups: the reference group's observations first (its first one is the
  // reference), then the other training groups', in `train` order; the test groups'.
  Split Expand(int reference_group, const std::vector<int>& train,
               const std::vector<int>& test) const {
    Split s;
    s.reference = members(reference_group).front();
    for (int i : members(reference_group)) s.train.push_back(i);
    for (int g : train) {
      if (g == reference_group) continue;
      for (int i : members(g)) s.train.push_back(i);
    }
    for (int g : test) {
      for (int i : members(g)) s.test.push_back(i);
    }
    return s;
  }

 private:
  std::map<std::int32_t, int> index_;
  std::vector<std::vector<int>> groups_;
  std::vector<int> group_of_;
};

absl::StatusOr<Split> ExplicitSplit(const std::vector<Observation>& obs, const PoseGroups& groups,
                                    const SplitOptions& opt, std::optional<int> reference) {
  ASSIGN_OR_RETURN(std::set<int> train, groups.FindAll(opt.train_pose_ids, "train_pose_ids"));
  ASSIGN_OR_RETURN(const std::set<int> test, groups.FindAll(opt.test_pose_ids, "test_pose_ids"));
  if (opt.train_pose_ids.empty()) {  // only a test list: the rest trains
    for (int g = 0; g < groups.size(); ++g) {
      if (!test.count(g)) train.insert(g);
    }
  }
  // Without an explicit reference: the first training pose in input order.
  const int ref = reference.value_or(train.empty() ? 0 : *train.begin());
  if (test.count(ref)) {
    return absl::InvalidArgumentError(absl::StrCat(
        "the reference pose ", obs[static_cast<size_t>(groups.members(ref).front())].pose_id,
        " is in split.test_pose_ids; it must be a training pose"));
  }
  return groups.Expand(ref, std::vector<int>(train.begin(), train.end()),
                       std::vector<int>(test.begin(), test.end()));
}

std::vector<int> Others(int num_groups, int reference) {
  std::vector<int> others;
  for (int i = 0; i < num_groups; ++i) {
    if (i != reference) others.push_back(i);
  }
  return others;
}

}  // namespace

absl::StatusOr<Split> MakeSplit(const std::vector<Observation>& obs, const SplitOptions& opt) {
  if (obs.empty()) {
    return absl::FailedPreconditionError("no observations: at least 4 poses are needed");
  }
  const PoseGroups groups(obs);
  std::optional<int> reference;
  if (opt.reference_pose_id.has_value()) {
    ASSIGN_OR_RETURN(reference, groups.Find(*opt.reference_pose_id, "reference_pose_id"));
  }
  if (!opt.train_pose_ids.empty() || !opt.test_pose_ids.empty()) {
    return ExplicitSplit(obs, groups, opt, reference);
  }
  const int ref = reference.value_or(0);
  const std::vector<int> others = Others(groups.size(), ref);
  const int n_test =
      static_cast<int>(std::lround(opt.test_fraction * static_cast<double>(others.size())));
  std::mt19937_64 rng(opt.seed);
  std::vector<int> shuffled = others;
  std::shuffle(shuffled.begin(), shuffled.end(), rng);
  const std::set<int> test_set(shuffled.begin(), shuffled.begin() + n_test);
  std::vector<int> train, test;
  for (int g : others) (test_set.count(g) ? test : train).push_back(g);
  return groups.Expand(ref, train, test);
}

absl::StatusOr<std::vector<Split>> KFoldSplits(const std::vector<Observation>& obs, int reference,
                                               int k, std::uint64_t seed) {
  const PoseGroups groups(obs);
  const int ref = groups.group_of(reference);
  std::vector<int> others = Others(groups.size(), ref);
  if (k > static_cast<int>(others.size())) {
    return absl::InvalidArgumentError(
        absl::StrFormat("k_folds %d exceeds the %d non-reference poses", k, others.size()));
  }
  std::mt19937_64 rng(seed ^ 0x9e3779b97f4a7c15ULL);
  std::shuffle(others.begin(), others.end(), rng);
  std::vector<Split> folds;
  for (int f = 0; f < k; ++f) {
    std::vector<int> train, test;
    for (size_t i = 0; i < others.size(); ++i) {
      (static_cast<int>(i % static_cast<size_t>(k)) == f ? test : train).push_back(others[i]);
    }
    std::sort(test.begin(), test.end());
    std::sort(train.begin(), train.end());
    folds.push_back(groups.Expand(ref, train, test));
  }
  return folds;
}

}  // namespace calib::calibration::internal
