// upload_bench: calibd on loopback, through calib::client.
//
//  1. latency of uploading one 1M-point scan and getting the estimated apex back (client
//     send + server validation, estimation, compression and SQLite write), with the
//     server's own estimate time;
//  2. sustained upload throughput (MB/s of packed float32 points) with 1 and with 4
//     concurrent clients, each uploading 1M-point scans in a loop (every call includes the
//     server's estimate, as in production).
//
// Starts its own calibd (the binary next to it in the build tree, or --calibd PATH) on a free
// port with a temporary data directory, or uses --server HOST:PORT. Prints figures; never
// fails on time.
//
//   build/bench/upload_bench [--points 1000000] [--reps 5] [--uploads 8] [--server H:P]
//                            [--database-url postgresql://...]
//
// The calibd it starts logs at debug level; the latency part reads its per-upload timing
// lines (receive, validate, estimate, waiting for the scan's encoding, store write) and
// prints their medians. --database-url runs that calibd on PostgreSQL instead of SQLite
// (e.g. under scripts/with-postgres.sh, which exports CALIB_TEST_POSTGRES_URL).
//
// Memory mode (--concurrent N, N >= 1; needs the calibd it starts): N clients upload one
// scan each at the same time, then the program prints calibd's peak RSS (VmHWM of
// /proc/PID/status) above its idle peak, and exits. Each run starts a fresh calibd, so
// the peak is that of this run only:
//
//   build/bench/upload_bench --points 5000000 --concurrent 4
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include "bench_flags.h"
#include "calib/client/client.h"
#include "calib/sim/scanner.h"
#include "proc_memory.h"
#include "process.h"

namespace {

using Clock = std::chrono::steady_clock;

double Ms(Clock::duration d) { return std::chrono::duration<double, std::milli>(d).count(); }

struct Args {
  std::size_t points = 1'000'000;
  int reps = 5;
  int uploads = 8;     // per throughput run, split over the clients
  int concurrent = 0;  // > 0: memory mode
  std::string server;
  std::string calibd = CALIBD_PATH;
  std::string database_url;  // empty: SQLite in the temporary data directory
};

// The server's own split of one upload, from calibd's debug line "upload S/P: N points,
// receive R ms, validate V ms, estimate E ms, then waited W ms for the encoding, store T ms".
struct ServerSplit {
  double receive = 0, validate = 0, estimate = 0, encode_wait = 0, store = 0;
};

std::vector<ServerSplit> ParseServerSplits(const std::string& log) {
  std::vector<ServerSplit> out;
  std::size_t at = 0;
  while ((at = log.find(" points, receive ", at)) != std::string::npos) {
    ServerSplit s;
    if (std::sscanf(log.c_str() + at,
                    " points, receive %lf ms, validate %lf ms, estimate %lf ms, then waited %lf "
                    "ms for the encoding, store %lf ms",
                    &s.receive, &s.validate, &s.estimate, &s.encode_wait, &s.store) == 5) {
      out.push_back(s);
    }
    ++at;
  }
  return out;
}

double Median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

const calib::bench::Flag<Args> kFlags[] = {
    {"--points", &Args::points},
    {"--reps", &Args::reps},
    {"--uploads", &Args::uploads},
    {"--concurrent", &Args::concurrent},
    {"--server", &Args::server},
    {"--calibd", &Args::calibd},
    {"--database-url", &Args::database_url},
};

}  // namespace

int main(int argc, char** argv) {
  Args args;
  if (!calib::bench::ParseFlags<Args>(argc, argv, kFlags, args)) return 2;

  // The scan: one jig, cluttered like a real cell scan (flange plate, 2 % outliers).
  calib::sim::ScanOptions scan_options;
  scan_options.target_points = args.points;
  scan_options.noise_sigma_mm = 0.02;
  scan_options.flange_plate = true;
  scan_options.outlier_fraction = 0.02;
  const calib::feature::JigPose pose =
      calib::sim::FacingPose(Eigen::Vector3d(20, -15, 700), 15, 30, 7);
  // target_points counts the jig's faces only: scale it until the whole scan (faces,
  // flange, outliers) has about --points points.
  absl::StatusOr<calib::sim::RenderedScan> scan;
  for (int round = 0; round < 3; ++round) {
    scan = calib::sim::RenderScan({}, {pose}, scan_options);
    if (!scan.ok()) {
      std::fprintf(stderr, "render: %s\n", scan.status().ToString().c_str());
      return 1;
    }
    const double ratio = static_cast<double>(args.points) / scan->cloud.size();
    if (std::abs(ratio - 1.0) < 0.02) break;
    scan_options.target_points = static_cast<std::size_t>(scan_options.target_points * ratio);
  }
  const auto& pts = scan->cloud.points;
  const absl::Span<const float> xyz(pts.front().data(), 3 * pts.size());
  const double mb = static_cast<double>(xyz.size() * sizeof(float)) / 1e6;
  const std::vector<double> joints = {0, 0, 80, 105, -90, 0};

  calib::testing::TempDir tmp;
  calib::testing::CalibdProcess calibd;
  std::string address = args.server;
  if (address.empty()) {
    std::vector<std::string> flags = {"--log-level", "debug", "--max-scan-points", "20000000"};
    if (!args.database_url.empty()) {
      flags.insert(flags.end(), {"--database-url", args.database_url});
    }
    absl::Status s = calibd.Start(args.calibd, tmp.path() + "/data", flags);
    if (!s.ok()) {
      std::fprintf(stderr, "start calibd: %s\n", s.ToString().c_str());
      return 1;
    }
    address = calibd.address();
  }
  absl::StatusOr<calib::client::Client> client = calib::client::Client::Connect(address);
  if (!client.ok()) {
    std::fprintf(stderr, "connect: %s\n", client.status().ToString().c_str());
    return 1;
  }
  absl::StatusOr<calib::v1::Session> session = client->CreateSession("rb5-850", "upload_bench");
  if (!session.ok()) {
    std::fprintf(stderr, "session: %s\n", session.status().ToString().c_str());
    return 1;
  }
  std::atomic<int> next_pose{0};

  if (args.concurrent > 0) {
    if (!calibd.running()) {
      std::fprintf(stderr, "--concurrent measures the calibd this program starts: drop --server\n");
      return 2;
    }
    const double idle_mb = calib::bench::ProcStatusMb(calibd.pid(), "VmHWM");
    std::atomic<int> failures{0};
    std::vector<std::thread> threads;
    const auto t0 = Clock::now();
    for (int k = 0; k < args.concurrent; ++k) {
      threads.emplace_back([&] {
        absl::StatusOr<calib::client::Client> c = calib::client::Client::Connect(address);
        absl::StatusOr<calib::v1::Capture> cap =
            c.ok() ? c->UploadCapture(session->session_id(), next_pose++, joints, xyz)
                   : absl::StatusOr<calib::v1::Capture>(c.status());
        if (!cap.ok()) {
          std::fprintf(stderr, "upload: %s\n", cap.status().ToString().c_str());
          ++failures;
        }
      });
    }
    for (auto& t : threads) t.join();
    const double peak_mb = calib::bench::ProcStatusMb(calibd.pid(), "VmHWM");
    std::printf(
        "memory: %d concurrent upload%s of %zu points (%.1f MB packed each) in %.2f s, %d "
        "failed: calibd peak RSS %.1f MB above idle (VmHWM idle %.1f MB, after %.1f MB) = "
        "%.2f x the bytes in flight\n",
        args.concurrent, args.concurrent == 1 ? "" : "s", pts.size(), mb,
        Ms(Clock::now() - t0) / 1e3, failures.load(), peak_mb - idle_mb, idle_mb, peak_mb,
        (peak_mb - idle_mb) / (mb * args.concurrent));
    return failures > 0 ? 1 : 0;
  }

  std::printf("upload_bench: calibd at %s (%s), scan of %zu points (%.1f MB packed), %u cores\n",
              address.c_str(),
              !calibd.running()           ? "--server"
              : args.database_url.empty() ? "SQLite"
                                          : "PostgreSQL",
              pts.size(), mb, std::thread::hardware_concurrency());

  // 1. Latency. The upload goes through the Connection directly (the same header + 256 KiB
  // chunks as Client::UploadCapture) to time when the last chunk was accepted by the
  // transport, separating sending from the server's work after the stream ends.
  std::vector<double> total_ms, server_ms, send_ms;
  auto timed_upload = [&](int pose_id, double* sent_at_ms) {
    const std::size_t chunk = 256 * 1024, bytes = xyz.size() * sizeof(float);
    const char* data = reinterpret_cast<const char*>(xyz.data());
    std::size_t offset = 0;
    bool header = false;
    const auto t0 = Clock::now();
    return client->connection().UploadCapture([&](calib::v1::UploadCaptureRequest& m) {
      if (!header) {
        header = true;
        auto* h = m.mutable_header();
        h->set_session_id(session->session_id());
        h->set_pose_id(pose_id);
        h->mutable_joints_deg()->Add(joints.begin(), joints.end());
        h->set_point_format(calib::v1::POINT_FORMAT_XYZ_F32_LE);
        h->set_point_count(static_cast<std::int64_t>(pts.size()));
        return true;
      }
      if (offset >= bytes) {
        *sent_at_ms = Ms(Clock::now() - t0);
        return false;
      }
      const std::size_t n = std::min(chunk, bytes - offset);
      m.set_chunk(data + offset, n);
      offset += n;
      return true;
    });
  };
  for (int r = 0; r < args.reps + 1; ++r) {
    double sent_ms = 0;
    const auto t0 = Clock::now();
    absl::StatusOr<calib::v1::UploadCaptureResponse> response = timed_upload(next_pose++, &sent_ms);
    const double ms = Ms(Clock::now() - t0);
    if (!response.ok()) {
      std::fprintf(stderr, "upload: %s\n", response.status().ToString().c_str());
      return 1;
    }
    const calib::v1::Capture* c = &response->capture();
    if (c->state() != calib::v1::CAPTURE_STATE_ACCEPTED) {
      std::fprintf(stderr, "scan rejected: %s\n", c->rejection_reason().c_str());
      return 1;
    }
    if (r == 0) {
      const double err =
          (Eigen::Vector3d(c->apex_mm().x(), c->apex_mm().y(), c->apex_mm().z()) - pose.apex_mm)
              .norm();
      std::printf("apex error vs simulator truth: %.2f um\n", 1e3 * err);
      continue;  // warm-up
    }
    total_ms.push_back(ms);
    send_ms.push_back(sent_ms);
    server_ms.push_back(c->feature().estimate_ms());
  }
  std::sort(send_ms.begin(), send_ms.end());
  std::sort(total_ms.begin(), total_ms.end());
  std::sort(server_ms.begin(), server_ms.end());
  std::printf(
      "latency upload+estimate of one %zu-point scan: median %.1f ms, min %.1f ms, max %.1f ms "
      "(%d runs)\n  of which: all chunks sent (median) %.1f ms, then the server's work until the "
      "answer %.1f ms, of that the apex estimate %.1f ms\n",
      pts.size(), total_ms[total_ms.size() / 2], total_ms.front(), total_ms.back(), args.reps,
      send_ms[send_ms.size() / 2], total_ms[total_ms.size() / 2] - send_ms[send_ms.size() / 2],
      server_ms[server_ms.size() / 2]);
  if (calibd.running()) {
    std::vector<ServerSplit> splits = ParseServerSplits(calibd.ReadLog());
    // The first line is the warm-up's.
    if (splits.size() > 1) splits.erase(splits.begin());
    auto median_of = [&](double ServerSplit::*field) {
      std::vector<double> v;
      for (const ServerSplit& s : splits) v.push_back(s.*field);
      return Median(v);
    };
    std::printf(
        "  calibd's own split (median of %zu): receive %.1f ms, validate %.1f ms, estimate "
        "%.1f ms (the scan is encoded meanwhile), then waited %.1f ms for the encoding, store "
        "write %.1f ms\n",
        splits.size(), median_of(&ServerSplit::receive), median_of(&ServerSplit::validate),
        median_of(&ServerSplit::estimate), median_of(&ServerSplit::encode_wait),
        median_of(&ServerSplit::store));
  }

  // 2. Throughput with 1 and 4 clients (each its own channel).
  for (int clients : {1, 4}) {
    const int per_client = std::max(1, args.uploads / clients);
    std::atomic<int> failures{0};
    const auto t0 = Clock::now();
    std::vector<std::thread> threads;
    for (int k = 0; k < clients; ++k) {
      threads.emplace_back([&] {
        absl::StatusOr<calib::client::Client> c = calib::client::Client::Connect(address);
        if (!c.ok()) {
          ++failures;
          return;
        }
        for (int u = 0; u < per_client; ++u) {
          absl::StatusOr<calib::v1::Capture> cap =
              c->UploadCapture(session->session_id(), next_pose++, joints, xyz);
          if (!cap.ok()) ++failures;
        }
      });
    }
    for (auto& t : threads) t.join();
    const double s = Ms(Clock::now() - t0) / 1e3;
    const int n = clients * per_client;
    std::printf(
        "throughput, %d client%s: %d uploads of %.1f MB in %.2f s = %.1f MB/s (%.2f scans/s)%s\n",
        clients, clients == 1 ? "" : "s", n, mb, s, n * mb / s, n / s, failures ? " FAILURES" : "");
  }
  return 0;
}
