// Private: the two solvers of Calibrate (lm.cc: Levenberg-Marquardt, paper.cc: the paper's
// pseudo-inverse iteration) and what they share (fit.cc).
#ifndef CALIB_CALIBRATION_SRC_FIT_H_
#define CALIB_CALIBRATION_SRC_FIT_H_

#include <Eigen/Core>
#include <string>
#include <vector>

#include "calib/calibration/calibrate.h"
#include "calib/calibration/options.h"
#include "calib/calibration/result.h"
#include "problem.h"
#include "split.h"

namespace calib::calibration::internal {

struct FitOutput {
  State state;
  std::vector<IterationRecord> history;
  bool converged = false;
  std::string reason;
  int iterations = 0;
  bool cancelled = false;
};

// Levenberg-Marquardt on the residuals of `problem` over the columns `free`, from `state`.
FitOutput FitLm(const Problem& problem, State state, const std::vector<int>& free,
                const CalibrationOptions& options, const Split& split,
                const ProgressCallback& progress);

// The paper's method (Eqs. 11-16): linearised squared distances, pseudo-inverse steps.
FitOutput FitPaper(const Problem& problem, State state, const std::vector<int>& free,
                   const CalibrationOptions& options, const Split& split,
                   const ProgressCallback& progress);

// The LM pieces, exposed for tests.
//
// Predicted decrease of the cost 0.5 |r|^2 for the step `step` under the Gauss-Newton
// model with gradient g = J^T r and a = J^T J: -(g.step + 0.5 step.a.step). For a linear
// problem it is exactly cost(x) - cost(x + step).
double PredictedReduction(const Eigen::VectorXd& g, const Eigen::MatrixXd& a,
                          const Eigen::VectorXd& step);
// Nielsen's damping update after an accepted step with gain ratio rho = actual /
// predicted decrease: lambda *= max(1/3, 1 - (2 rho - 1)^3).
double DampingAfterAcceptedStep(double lambda, double rho);

// RMS of a residual vector (0 for none).
double Rms(const Eigen::VectorXd& r);

// The columns `free` of `j`.
Eigen::MatrixXd Columns(const Eigen::MatrixXd& j, const std::vector<int>& free);

// Norm of a step with lengths in mm and angles in degrees (as IterationRecord::step_norm).
// `num_model_columns`: Problem::num_model_columns (the transform's columns come after).
double StepNormInterface(const std::vector<int>& free, const Eigen::VectorXd& step, int n,
                         int num_model_columns);

// True when the step is below options.parameter_tolerance relative to the free values.
bool StepIsTiny(const State& state, const std::vector<int>& free, const Eigen::VectorXd& step,
                double parameter_tolerance);

// Test RMS of reference distances for the history (0 if no test poses).
double TestRms(const State& state, const std::vector<Observation>& obs, const Split& split);

// Appends `rec` to the history and calls `progress`; false (and out->cancelled) when the
// callback asks to stop.
bool Report(const ProgressCallback& progress, FitOutput* out, const IterationRecord& rec);

}  // namespace calib::calibration::internal

#endif  // CALIB_CALIBRATION_SRC_FIT_H_
