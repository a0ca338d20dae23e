// calibration_bench: time and accuracy of a 64-pose identification on the simulated paper
// cell (true arm = paper Table 3, nominal = Table 2, 1 reference + 50 training + 13 held-out
// poses), for each variant. Prints figures; never passes or fails.
//
//   calibration_bench [--seeds N] [--repeats R] [--noise MM]
#include <Eigen/Geometry>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "calib/calibration/calibrate.h"
#include "calib/kinematics/presets.h"
#include "calib/sim/cell.h"

namespace {

using calib::calibration::CalibrationOptions;
using calib::calibration::Loss;
using calib::calibration::MeasurementModel;
using calib::calibration::Method;
using calib::calibration::Observation;
using calib::calibration::PairMode;

struct Variant {
  const char* name;
  Method method;
  PairMode pairs;
  MeasurementModel model;
  Loss loss;
};

// The cell's measured apexes, and jig orientations: the true ones turned by a random
// rotation of `orientation_noise_deg` per axis (seeded by the cell's seed).
std::vector<Observation> ToObservations(const calib::sim::VirtualCell& cell,
                                        double orientation_noise_deg, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0.0, orientation_noise_deg * std::numbers::pi / 180.0);
  std::vector<Observation> obs;
  for (const auto& p : cell.poses) {
    const Eigen::Vector3d w(g(rng), g(rng), g(rng));
    const Eigen::Matrix3d turn =
        w.norm() > 0 ? Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix()
                     : Eigen::Matrix3d::Identity();
    obs.push_back({p.pose_id, p.joints_deg, p.measured_apex_mm, turn * p.true_jig_pose.rotation});
  }
  return obs;
}

// CPU time of this process (user + system) in ms: less sensitive than wall time to other
// processes competing for the 2 cores.
double CpuMs() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) * 1e3 + static_cast<double>(ts.tv_nsec) * 1e-6;
}

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  int seeds = 10;
  int repeats = 20;
  double noise = 0.02;
  double orientation_noise_deg = 0.02;
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--orientation-noise-deg")) {
      orientation_noise_deg = std::atof(argv[i + 1]);
    }
    if (!std::strcmp(argv[i], "--seeds")) seeds = std::atoi(argv[i + 1]);
    if (!std::strcmp(argv[i], "--repeats")) repeats = std::atoi(argv[i + 1]);
    if (!std::strcmp(argv[i], "--noise")) noise = std::atof(argv[i + 1]);
  }
  const Variant variants[] = {
      {"paper (Eqs. 11-16, pinv)", Method::kPaper, PairMode::kReferencePose,
       MeasurementModel::kDistance, Loss::kNone},
      {"LM, reference pairs", Method::kLevenbergMarquardt, PairMode::kReferencePose,
       MeasurementModel::kDistance, Loss::kNone},
      {"LM, all pairs (default)", Method::kLevenbergMarquardt, PairMode::kAllPairs,
       MeasurementModel::kDistance, Loss::kNone},
      {"LM, all pairs, Cauchy 0.05", Method::kLevenbergMarquardt, PairMode::kAllPairs,
       MeasurementModel::kDistance, Loss::kCauchy},
      {"LM, position model", Method::kLevenbergMarquardt, PairMode::kAllPairs,
       MeasurementModel::kPosition, Loss::kNone},
      {"LM, pose model", Method::kLevenbergMarquardt, PairMode::kAllPairs, MeasurementModel::kPose,
       Loss::kNone},
  };
  std::printf(
      "calibration_bench: 64 poses (1 ref + 50 train + 13 test), apex noise %.3f mm, "
      "orientation noise %.3f deg (pose model), %d seeds, %d timed repeats per seed\n\n",
      noise, orientation_noise_deg, seeds, repeats);
  std::printf(
      "| variant | wall median [ms] | wall min [ms] | CPU median [ms] | iterations | identified | "
      "test RMS before [mm] | test RMS after [mm] | true arm [mm] | after/true "
      "(mean, max) | test max after [mm] | train mean after [mm] |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  std::vector<calib::sim::VirtualCell> cells;
  for (int s = 1; s <= seeds; ++s) {
    calib::sim::CellOptions co;
    co.seed = static_cast<std::uint64_t>(s);
    co.apex_noise_mm = noise;
    auto cell = calib::sim::SimulateCell(co);
    if (!cell.ok()) {
      std::fprintf(stderr, "cell: %s\n", std::string(cell.status().message()).c_str());
      return 1;
    }
    cells.push_back(*cell);
  }
  for (const Variant& v : variants) {
    CalibrationOptions o;
    o.method = v.method;
    o.pairs = v.pairs;
    o.model = v.model;
    o.loss = v.loss;
    o.loss_scale_mm = 0.05;
    o.split.test_fraction = 13.0 / 63.0;
    std::vector<double> times, cpu_times;
    double iters = 0, ident = 0, before = 0, after = 0, truth = 0, ratio = 0, ratio_max = 0,
           test_max = 0, train_mean = 0;
    for (std::size_t ci = 0; ci < cells.size(); ++ci) {
      const calib::sim::VirtualCell& cell = cells[ci];
      const auto obs = ToObservations(cell, orientation_noise_deg, 1000 + ci);
      absl::StatusOr<calib::calibration::CalibrationResult> r;
      for (int k = 0; k < repeats; ++k) {
        const double c0 = CpuMs();
        const auto t0 = std::chrono::steady_clock::now();
        r = calib::calibration::Calibrate(cell.nominal, obs, o);
        const auto t1 = std::chrono::steady_clock::now();
        cpu_times.push_back(CpuMs() - c0);
        times.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
      }
      if (!r.ok()) {
        std::fprintf(stderr, "%s: %s\n", v.name, std::string(r.status().message()).c_str());
        return 1;
      }
      std::vector<Observation> test;
      for (const auto& ob : obs) {
        if (ob.pose_id == r->diagnostics.reference_pose_id) test.push_back(ob);
      }
      for (const auto& id : r->diagnostics.test_pose_ids) {
        for (const auto& ob : obs) {
          if (ob.pose_id == id) test.push_back(ob);
        }
      }
      const auto t = calib::calibration::EvaluateDistanceErrors(cell.true_model, test);
      const double n = static_cast<double>(cells.size());
      iters += r->iterations / n;
      ident += r->diagnostics.num_identified / n;
      before += r->stats.test_before.rms_mm / n;
      after += r->stats.test_after.rms_mm / n;
      truth += t->rms_mm / n;
      ratio += r->stats.test_after.rms_mm / t->rms_mm / n;
      ratio_max = std::max(ratio_max, r->stats.test_after.rms_mm / t->rms_mm);
      test_max += r->stats.test_after.max_abs_mm / n;
      train_mean += r->stats.train_after.mean_abs_mm / n;
    }
    std::printf(
        "| %s | %.2f | %.2f | %.2f | %.1f | %.1f | %.4f | %.4f | %.4f | %.3f, %.3f | %.4f | "
        "%.4f |\n",
        v.name, Median(times), *std::min_element(times.begin(), times.end()), Median(cpu_times),
        iters, ident, before, after, truth, ratio, ratio_max, test_max, train_mean);
  }
  return 0;
}
