// Scanner, scan I/O and stored-scan codec speed: prints figures, never fails on time.
//   build/bench/scan_bench
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <string>
#include <tuple>

#include "calib/cloud/scan_io.h"
#include "calib/sim/scanner.h"
#include "calib/storage/scan_codec.h"

namespace {

template <typename F>
double BestMs(int reps, F&& f) {
  double best = 1e30;
  for (int r = 0; r < reps; ++r) {
    const auto t0 = std::chrono::steady_clock::now();
    f();
    const auto t1 = std::chrono::steady_clock::now();
    best = std::min(best, std::chrono::duration<double, std::milli>(t1 - t0).count());
  }
  return best;
}

}  // namespace

int main() {
  using calib::sim::ScanOptions;
  const calib::feature::CubeCornerJig jig;  // 50 mm legs
  const calib::feature::JigPose pose = calib::sim::FacingPose({10, -5, 700}, 10, 20, 1);
  std::printf("RenderScan (5 %% outliers, sigma 0.02 mm), best of 5:\n");
  for (bool flange : {false, true}) {
    for (std::size_t n : {20'000u, 200'000u, 1'000'000u}) {
      ScanOptions o;
      o.target_points = n;
      o.outlier_fraction = 0.05;
      o.flange_plate = flange;
      std::size_t points = 0;
      const double ms =
          BestMs(5, [&] { points = calib::sim::RenderScan(jig, {pose}, o)->cloud.size(); });
      std::printf("  target %7zu%s: %8zu points  %7.1f ms  (%.0f ns/point)\n", n,
                  flange ? " + flange" : "         ", points, ms, 1e6 * ms / points);
    }
  }
  ScanOptions o;
  o.target_points = 1'000'000;
  o.outlier_fraction = 0.05;
  const calib::cloud::PointCloud cloud = calib::sim::RenderScan(jig, {pose}, o)->cloud;
  const auto dir = std::filesystem::temp_directory_path();
  const std::string bin = (dir / "calib_scan_bench_b.ply").string();
  const std::string asc = (dir / "calib_scan_bench_a.ply").string();
  const std::string xyz = (dir / "calib_scan_bench.xyz").string();
  std::printf("Scan I/O, %zu points (best of 5 / of 2 for text):\n", cloud.size());
  std::printf("  write binary PLY %7.1f ms\n",
              BestMs(5, [&] { (void)calib::cloud::WritePly(bin, cloud); }));
  std::printf("  write ascii PLY  %7.1f ms\n",
              BestMs(2, [&] { (void)calib::cloud::WritePly(asc, cloud, false); }));
  std::printf("  write XYZ        %7.1f ms\n",
              BestMs(2, [&] { (void)calib::cloud::WriteXyz(xyz, cloud); }));
  for (const auto& [name, path, reps] :
       {std::tuple{"binary PLY", bin, 5}, std::tuple{"ascii PLY ", asc, 2},
        std::tuple{"XYZ       ", xyz, 2}}) {
    bool ok = true;
    const double ms = BestMs(reps, [&] { ok = calib::cloud::ReadScan(path).ok() && ok; });
    std::printf("  read %s  %7.1f ms%s\n", name, ms, ok ? "" : "  (READ FAILED)");
  }
  std::filesystem::remove(bin);
  std::filesystem::remove(asc);
  std::filesystem::remove(xyz);

  // How calibd stores the raw scan (calib/storage/scan_codec.h), on the same cloud.
  const std::string raw(reinterpret_cast<const char*>(cloud.points.data()),
                        cloud.points.size() * sizeof(cloud.points[0]));
  std::printf("Stored-scan codec, %.1f MB of packed float32 (best of 5):\n", raw.size() / 1e6);
  auto codec_row = [&](const char* name, auto encode) {
    absl::StatusOr<calib::storage::EncodedScan> encoded;
    const double enc_ms = BestMs(5, [&] { encoded = encode(); });
    bool same = false;
    const double dec_ms = BestMs(5, [&] {
      absl::StatusOr<std::string> back = calib::storage::DecodeScan(*encoded);
      same = back.ok() && *back == raw;
    });
    std::printf("  %-22s ratio %.3f  encode %6.1f ms  decode %6.1f ms%s\n", name,
                static_cast<double>(encoded->data.size()) / raw.size(), enc_ms, dec_ms,
                same ? "" : "  (ROUND TRIP FAILED)");
  };
  for (int level : {-5, -1, 1, 3}) {
    const std::string name = "shuffle4x64k+zstd " + std::to_string(level);
    codec_row(name.c_str(), [&] { return calib::storage::EncodeScan(raw, level); });
  }
  codec_row("shuffle4+zlib (old) 1", [&] { return calib::storage::EncodeScanZlib(raw, 1); });
  return 0;
}
