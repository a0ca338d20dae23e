// What the two solvers share: norms, the convergence test on the step, progress reports.
#include "fit.h"

#include <cmath>

#include "absl/strings/str_format.h"
#include "calib/base/units.h"

namespace calib::calibration::internal {

double Rms(const Eigen::VectorXd& r) {
  return r.size() ? std::sqrt(r.squaredNorm() / static_cast<double>(r.size())) : 0.0;
}

Eigen::MatrixXd Columns(const Eigen::MatrixXd& j, const std::vector<int>& free) {
  Eigen::MatrixXd out(j.rows(), static_cast<Eigen::Index>(free.size()));
  for (size_t i = 0; i < free.size(); ++i) out.col(static_cast<Eigen::Index>(i)) = j.col(free[i]);
  return out;
}

double StepNormInterface(const std::vector<int>& free, const Eigen::VectorXd& step, int n,
                         int num_model_columns) {
  const int np = num_model_columns;
  double s2 = 0;
  for (size_t i = 0; i < free.size(); ++i) {
    const int c = free[i];
    const bool angle = c < np ? ModelColumnIsAngle(c, n) : (c < np + 3);
    const double v = step[static_cast<Eigen::Index>(i)] * (angle ? kRadToDeg : 1.0);
    s2 += v * v;
  }
  return std::sqrt(s2);
}

namespace {

// Norm of the free parameter values in internal units (for the relative step test).
double ValueNorm(const State& st, const std::vector<int>& free) {
  const int n = st.robot.num_joints();
  const int np = kinematics::NumParameters(n) + 3 * static_cast<int>(st.marker_offsets.size());
  double s2 = 0;
  for (int c : free) {
    double v = 0;
    if (c < np) {
      v = ModelColumnValue(st, c);
      if (ModelColumnIsAngle(c, n)) v /= kRadToDeg;
    } else if (c >= np + 3 && c < np + kTransformParams) {
      v = st.translation[c - np - 3];
    }
    s2 += v * v;
  }
  return std::sqrt(s2);
}

}  // namespace

bool StepIsTiny(const State& state, const std::vector<int>& free, const Eigen::VectorXd& step,
                double parameter_tolerance) {
  return step.norm() <= parameter_tolerance * (ValueNorm(state, free) + parameter_tolerance);
}

double TestRms(const State& st, const std::vector<Observation>& obs, const Split& split) {
  if (split.test.empty()) return 0.0;
  return DistanceStats(st.robot, st.marker_offsets, obs, split.reference, split.test).rms_mm;
}

bool Report(const ProgressCallback& progress, FitOutput* out, const IterationRecord& rec) {
  out->history.push_back(rec);
  if (progress && !progress(rec)) {
    out->cancelled = true;
    return false;
  }
  return true;
}

}  // namespace calib::calibration::internal
