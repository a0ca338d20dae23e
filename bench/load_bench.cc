// load_bench: a factory's worth of cells against one calibd (issue 8: "16 cells x 64 scans
// at once, then 16 calibrations").
//
//  1. renders one virtual RB5-850 cell (calib::sim: 64 poses, one scan of about --points
//     points per pose, the paper's Table 3 as the true arm);
//  2. starts calibd (the binary next to it in the build tree, or --calibd PATH) on a free
//     loopback port with a temporary data directory;
//  3. --cells clients at once, each its own channel and session, each uploading the --scans
//     scans one after the other through calib::client (a cell controller's loop; an upload
//     refused with RESOURCE_EXHAUSTED, the server's "busy, retry later", is retried after
//     200 ms and counted);
//  4. then one calibration per session, all submitted at once, each waited for;
//  5. prints errors by code, retries, wall times, the calibrations' held-out RMS and
//     calibd's peak RSS (VmHWM) above its idle peak.
// Figures, never a pass/fail on time. Extra calibd flags after "--".
//
//   build/bench/load_bench [--cells 16] [--scans 64] [--points 200000] [-- --workers 2]
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <map>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "absl/status/status.h"
#include "bench_flags.h"
#include "calib/client/client.h"
#include "calib/sim/cell.h"
#include "proc_memory.h"
#include "process.h"

namespace {

using Clock = std::chrono::steady_clock;

double Seconds(Clock::duration d) { return std::chrono::duration<double>(d).count(); }

struct Args {
  int cells = 16;
  int scans = 64;
  std::size_t points = 200'000;
  std::string calibd = CALIBD_PATH;
  std::vector<std::string> calibd_flags;
};

const calib::bench::Flag<Args> kFlags[] = {
    {"--cells", &Args::cells},
    {"--scans", &Args::scans},
    {"--points", &Args::points},
    {"--calibd", &Args::calibd},
};

// Errors by status code, shared by the cell threads.
class ErrorCount {
 public:
  void Add(const absl::Status& s) {
    std::lock_guard<std::mutex> lock(mu_);
    ++by_code_[absl::StatusCodeToString(s.code())];
    if (first_.empty()) first_ = s.ToString();
  }
  void Print(const char* what) {
    std::lock_guard<std::mutex> lock(mu_);
    int total = 0;
    for (const auto& [code, n] : by_code_) total += n;
    std::printf("  %s errors: %d", what, total);
    for (const auto& [code, n] : by_code_) std::printf(" (%s: %d)", code.c_str(), n);
    if (!first_.empty()) std::printf("; first: %s", first_.c_str());
    std::printf("\n");
  }

 private:
  std::mutex mu_;
  std::map<std::string, int> by_code_;
  std::string first_;
};

}  // namespace

int main(int argc, char** argv) {
  Args args;
  if (!calib::bench::ParseFlags<Args>(argc, argv, kFlags, args, &args.calibd_flags)) return 2;

  // 1. The cell. ScanOptions::target_points counts the jig's faces.
  calib::sim::CellOptions cell_options;
  cell_options.num_poses = args.scans;
  cell_options.render_scans = true;
  cell_options.scan.target_points = args.points;
  cell_options.scan.noise_sigma_mm = 0.02;
  const auto t_render = Clock::now();
  absl::StatusOr<calib::sim::VirtualCell> cell = calib::sim::SimulateCell(cell_options);
  if (!cell.ok()) {
    std::fprintf(stderr, "simulate: %s\n", cell.status().ToString().c_str());
    return 1;
  }
  std::size_t total_points = 0;
  for (const calib::sim::CellPose& p : cell->poses) total_points += p.scan->cloud.size();
  const double scan_mb = 12.0 * static_cast<double>(total_points) / cell->poses.size() / 1e6;
  std::printf("load_bench: %d cells x %d scans of %.0f points on average (%.2f MB packed), "
              "rendered in %.1f s, %u cores\n",
              args.cells, args.scans, static_cast<double>(total_points) / cell->poses.size(),
              scan_mb, Seconds(Clock::now() - t_render), std::thread::hardware_concurrency());

  // 2. calibd.
  calib::testing::TempDir tmp;
  calib::testing::CalibdProcess calibd;
  std::vector<std::string> flags = {"--log-level", "warn"};
  flags.insert(flags.end(), args.calibd_flags.begin(), args.calibd_flags.end());
  if (absl::Status s = calibd.Start(args.calibd, tmp.path() + "/data", flags); !s.ok()) {
    std::fprintf(stderr, "start calibd: %s\n", s.ToString().c_str());
    return 1;
  }
  const double idle_mb = calib::bench::ProcStatusMb(calibd.pid(), "VmHWM");

  // 3. Every cell uploads at once.
  ErrorCount upload_errors, calibration_errors;
  std::atomic<int> retries{0}, accepted{0};
  std::vector<std::string> sessions(args.cells);
  const auto t_upload = Clock::now();
  std::vector<std::thread> threads;
  for (int k = 0; k < args.cells; ++k) {
    threads.emplace_back([&, k] {
      absl::StatusOr<calib::client::Client> c = calib::client::Client::Connect(calibd.address());
      absl::StatusOr<calib::v1::Session> session =
          c.ok() ? c->CreateSession("rb5-850", "load_bench cell " + std::to_string(k))
                 : absl::StatusOr<calib::v1::Session>(c.status());
      if (!session.ok()) {
        upload_errors.Add(session.status());
        return;
      }
      sessions[k] = session->session_id();
      for (const calib::sim::CellPose& pose : cell->poses) {
        const auto& pts = pose.scan->cloud.points;
        const absl::Span<const float> xyz(pts.front().data(), 3 * pts.size());
        absl::StatusOr<calib::v1::Capture> cap;
        for (int attempt = 0; attempt < 100; ++attempt) {
          cap = c->UploadCapture(sessions[k], pose.pose_id, pose.joints_deg, xyz);
          if (!absl::IsResourceExhausted(cap.status())) break;
          ++retries;
          std::this_thread::sleep_for(std::chrono::milliseconds(200));
        }
        if (!cap.ok()) {
          upload_errors.Add(cap.status());
        } else if (cap->state() == calib::v1::CAPTURE_STATE_ACCEPTED) {
          ++accepted;
        }
      }
    });
  }
  for (std::thread& t : threads) t.join();
  threads.clear();
  const double upload_s = Seconds(Clock::now() - t_upload);
  const double upload_peak_mb = calib::bench::ProcStatusMb(calibd.pid(), "VmHWM");
  const int uploads = args.cells * args.scans;
  std::printf("uploads: %d in %.2f s (%.1f scans/s, %.1f MB/s), %d accepted, %d retried "
              "after RESOURCE_EXHAUSTED\n",
              uploads, upload_s, uploads / upload_s, uploads * scan_mb / upload_s, accepted.load(),
              retries.load());
  upload_errors.Print("upload");

  // 4. One calibration per session, all at once.
  std::vector<double> held_out_rms_mm;
  std::mutex rms_mu;
  const auto t_calibrate = Clock::now();
  for (int k = 0; k < args.cells; ++k) {
    if (sessions[k].empty()) continue;
    threads.emplace_back([&, k] {
      absl::StatusOr<calib::client::Client> c = calib::client::Client::Connect(calibd.address());
      absl::StatusOr<calib::v1::Job> job = c.ok() ? c->SubmitCalibration(sessions[k])
                                                  : absl::StatusOr<calib::v1::Job>(c.status());
      if (job.ok()) job = c->Wait(job->job_id());
      if (job.ok() && job->state() != calib::v1::JOB_STATE_SUCCEEDED) {
        job = absl::InternalError("job " + job->job_id() + " ended " +
                                  calib::v1::JobState_Name(job->state()) + ": " +
                                  job->error().message());
      }
      if (!job.ok()) {
        calibration_errors.Add(job.status());
        return;
      }
      absl::StatusOr<calib::v1::CalibrationResult> r = c->GetResult(job->job_id());
      if (!r.ok()) {
        calibration_errors.Add(r.status());
        return;
      }
      std::lock_guard<std::mutex> lock(rms_mu);
      held_out_rms_mm.push_back(r->stats().test_after().rms_mm());
    });
  }
  for (std::thread& t : threads) t.join();
  const double calibrate_s = Seconds(Clock::now() - t_calibrate);
  std::sort(held_out_rms_mm.begin(), held_out_rms_mm.end());
  std::printf("calibrations: %zu succeeded in %.2f s", held_out_rms_mm.size(), calibrate_s);
  if (!held_out_rms_mm.empty()) {
    std::printf(", held-out RMS after %.4f to %.4f mm", held_out_rms_mm.front(),
                held_out_rms_mm.back());
  }
  std::printf("\n");
  calibration_errors.Print("calibration");
  const double peak_mb = calib::bench::ProcStatusMb(calibd.pid(), "VmHWM");
  std::printf("calibd peak RSS above idle: %.1f MB during the uploads, %.1f MB overall (VmHWM "
              "idle %.1f MB, end %.1f MB)\n",
              upload_peak_mb - idle_mb, peak_mb - idle_mb, idle_mb, peak_mb);
  return 0;
}
