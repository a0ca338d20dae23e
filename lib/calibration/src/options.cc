#include "calib/calibration/options.h"

#include <cmath>
#include <set>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "calib/calibration/result.h"

namespace calib::calibration {

absl::Status CalibrationOptions::Validate() const {
  auto bad = [](const std::string& msg) { return absl::InvalidArgumentError(msg); };
  if (max_iterations < 1 || max_iterations > 10000) {
    return bad(absl::StrCat("max_iterations must be in [1, 10000], got ", max_iterations));
  }
  for (auto [name, v] : {std::pair{"function_tolerance", function_tolerance},
                         std::pair{"parameter_tolerance", parameter_tolerance},
                         std::pair{"gradient_tolerance", gradient_tolerance}}) {
    if (!std::isfinite(v) || v < 0 || v >= 1) {
      return bad(absl::StrFormat("%s must be in [0, 1), got %g", name, v));
    }
  }
  if (loss != Loss::kNone && !(std::isfinite(loss_scale_mm) && loss_scale_mm > 0)) {
    return bad(
        absl::StrFormat("loss_scale_mm must be > 0 with a robust loss, got %g", loss_scale_mm));
  }
  if (!(std::isfinite(orientation_weight_mm_per_deg) && orientation_weight_mm_per_deg > 0 &&
        orientation_weight_mm_per_deg <= 1000)) {
    return bad(absl::StrFormat("orientation_weight_mm_per_deg must be in (0, 1000], got %g",
                               orientation_weight_mm_per_deg));
  }
  if (method == Method::kPaper && model != MeasurementModel::kDistance) {
    return bad("method 'paper' supports only the distance model (model = distance)");
  }
  if (method == Method::kPaper && loss != Loss::kNone) {
    return bad("method 'paper' has no robust loss (use loss = none or method = lm)");
  }
  if (!std::isfinite(split.test_fraction) || split.test_fraction < 0 || split.test_fraction >= 1) {
    return bad(
        absl::StrFormat("split.test_fraction must be in [0, 1), got %g", split.test_fraction));
  }
  if (k_folds < 0 || k_folds > 1000) {
    return bad(absl::StrCat("k_folds must be 0 (off) or in [2, 1000], got ", k_folds));
  }
  if (!(identifiability_threshold > 0 && identifiability_threshold < 1)) {
    return bad(absl::StrFormat("identifiability_threshold must be in (0, 1), got %g",
                               identifiability_threshold));
  }
  if (!std::isfinite(min_pose_separation_deg) || min_pose_separation_deg < 0) {
    return bad(
        absl::StrFormat("min_pose_separation_deg must be >= 0, got %g", min_pose_separation_deg));
  }
  if (max_residuals < 10 || max_residuals > 10000000) {
    return bad(absl::StrCat("max_residuals must be in [10, 10000000], got ", max_residuals));
  }
  std::set<std::string> pinned(pinned_parameters.begin(), pinned_parameters.end());
  for (const auto& f : freed_parameters) {
    if (pinned.count(f)) {
      return bad(
          absl::StrCat("parameter '", f, "' is both pinned and freed; remove it from one list"));
    }
  }
  if (marker_offsets_mm.size() > kMaxExtraMarkers) {
    return bad(absl::StrFormat("marker_offsets_mm has %d markers, at most %d are supported",
                               marker_offsets_mm.size(), kMaxExtraMarkers));
  }
  if (!marker_offsets_mm.empty() && method == Method::kPaper) {
    return bad(
        "marker_offsets_mm (several markers per pose) needs method lm; the paper's "
        "method fits distances to one reference point only");
  }
  if (!marker_offsets_mm.empty() && model == MeasurementModel::kPose) {
    return bad(
        "marker_offsets_mm (several markers per pose) works with the distance and "
        "position models, not the pose model");
  }
  for (size_t m = 0; m < marker_offsets_mm.size(); ++m) {
    for (double v : marker_offsets_mm[m]) {
      if (!std::isfinite(v) || std::abs(v) > 10000) {
        return bad(absl::StrFormat(
            "marker_offsets_mm[%d] (marker %d) must be finite and within 10 m, got %g", m, m + 1,
            v));
      }
    }
    for (size_t k = 0; k < m; ++k) {
      double d2 = 0;
      for (int a = 0; a < 3; ++a) {
        d2 += (marker_offsets_mm[m][a] - marker_offsets_mm[k][a]) *
              (marker_offsets_mm[m][a] - marker_offsets_mm[k][a]);
      }
      if (d2 < 1.0) {
        return bad(
            absl::StrFormat("markers %d and %d have offsets less than 1 mm apart: give "
                            "each marker its own nominal offset",
                            k + 1, m + 1));
      }
    }
  }
  const std::set<std::int32_t> train(split.train_pose_ids.begin(), split.train_pose_ids.end());
  for (std::int32_t t : split.test_pose_ids) {
    if (train.count(t)) {
      return bad(
          absl::StrCat("pose ", t, " is in both split.train_pose_ids and split.test_pose_ids"));
    }
  }
  return absl::OkStatus();
}

const char* MethodName(Method method) { return method == Method::kPaper ? "paper" : "lm"; }
const char* PairModeName(PairMode pairs) {
  return pairs == PairMode::kReferencePose ? "reference" : "all-pairs";
}
const char* ModelName(MeasurementModel model) {
  switch (model) {
    case MeasurementModel::kDistance:
      return "distance";
    case MeasurementModel::kPosition:
      return "position";
    case MeasurementModel::kPose:
      return "pose";
  }
  return "distance";
}
const char* LossName(Loss loss) {
  // In the order of the enum.
  static constexpr const char* kNames[] = {"none", "huber", "cauchy"};
  const int i = static_cast<int>(loss);
  return i >= 0 && i < 3 ? kNames[i] : "none";
}

const ParameterReport* CalibrationResult::Find(const std::string& name) const {
  for (const auto& p : parameters) {
    if (p.name == name) return &p;
  }
  return nullptr;
}

}  // namespace calib::calibration
