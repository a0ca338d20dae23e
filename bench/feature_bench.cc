// feature_bench: apex estimation, ours vs. the least-squares floor vs. the best PCL peer.
//
// In one process, on the same generated scans (calib::sim, noise 0.02 mm along the ray,
// 5 % outliers in the jig's box, optionally the flange disc), runs
//   * ours, kRefined (the default)            calib::feature::EstimateApex
//   * ours, kPaper (the paper's algorithm)     calib::feature::EstimateApex
//   * the LS floor: 3 PCA planes on the simulator's TRUE face labels + Eq. 2
//   * PCL peer: pcl::SACSegmentation RANSAC plane (threshold 0.1 mm), planes extracted one
//     after the other until three of them form a perpendicular corner (at most 5 planes, so
//     a flange plate does not push a face out), then a double-precision LS refit of each
//     face on inliers re-selected from the full cloud near the corner, twice, and Eq. 2.
// and prints, per scan size: median time, apex error mean +- std (max) in micrometres,
// failures, and the speed ratio PCL / ours. Ours: the median of 3 runs per scan; PCL: one
// run per scan (it takes seconds); then the median over the scans. This is a program that
// prints figures, not a pass/fail test.
//
// Usage: feature_bench [--quick] [--points N] [--seeds N]
//   --quick: 3 seeds, no 1M rows; --points N: only scans of N face points (with and
//   without flange); --seeds N: N scans per row.
#include <pcl/ModelCoefficients.h>
#include <pcl/filters/extract_indices.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/sample_consensus/method_types.h>
#include <pcl/sample_consensus/model_types.h>
#include <pcl/segmentation/sac_segmentation.h>

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "calib/feature/apex.h"
#include "calib/sim/scanner.h"

namespace {

using calib::feature::ApexOptions;
using calib::feature::ApexStrategy;
using calib::feature::CubeCornerJig;
using calib::feature::JigPose;
using Eigen::Matrix3d;
using Eigen::Vector3d;

double NowMs() {
  return std::chrono::duration<double, std::milli>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

struct Plane {
  Vector3d n;
  double d;  // n . p = d
};

std::optional<Vector3d> Intersect(const std::array<Plane, 3>& p) {
  Matrix3d a;
  Vector3d b;
  for (int k = 0; k < 3; ++k) {
    a.row(k) = p[static_cast<std::size_t>(k)].n.transpose();
    b[k] = p[static_cast<std::size_t>(k)].d;
  }
  const Eigen::FullPivLU<Matrix3d> lu(a);
  if (!lu.isInvertible()) return std::nullopt;
  return Vector3d(lu.solve(b));
}

// PCA plane of the selected points, in double, centred at `near`.
Plane PcaPlane(const std::vector<Eigen::Vector3f>& pts, const std::vector<std::size_t>& idx,
               const Vector3d& near) {
  Vector3d mean = Vector3d::Zero();
  for (std::size_t i : idx) mean += pts[i].cast<double>() - near;
  mean /= static_cast<double>(idx.size());
  Matrix3d cov = Matrix3d::Zero();
  for (std::size_t i : idx) {
    const Vector3d d = pts[i].cast<double>() - near - mean;
    cov += d * d.transpose();
  }
  const Eigen::SelfAdjointEigenSolver<Matrix3d> es(cov);
  const Vector3d n = es.eigenvectors().col(0);
  return Plane{n, n.dot(mean + near)};
}

// The floor: PCA planes on the true labels.
std::optional<Vector3d> LsFloor(const calib::sim::RenderedScan& scan, const Vector3d& near) {
  std::array<Plane, 3> planes;
  for (int j = 0; j < 3; ++j) {
    std::vector<std::size_t> idx;
    for (std::size_t i = 0; i < scan.labels.size(); ++i) {
      if (scan.labels[i] == j) idx.push_back(i);
    }
    if (idx.size() < 3) return std::nullopt;
    planes[static_cast<std::size_t>(j)] = PcaPlane(scan.cloud.points, idx, near);
  }
  return Intersect(planes);
}

// The PCL peer pipeline.
std::optional<Vector3d> PclPeer(const calib::cloud::PointCloud& cloud, double leg_mm) {
  pcl::PointCloud<pcl::PointXYZ>::Ptr rest(new pcl::PointCloud<pcl::PointXYZ>);
  rest->points.reserve(cloud.size());
  for (const Eigen::Vector3f& p : cloud.points) rest->points.emplace_back(p.x(), p.y(), p.z());
  rest->width = static_cast<std::uint32_t>(rest->points.size());
  rest->height = 1;
  pcl::SACSegmentation<pcl::PointXYZ> seg;
  seg.setOptimizeCoefficients(false);  // we refit in double below
  seg.setModelType(pcl::SACMODEL_PLANE);
  seg.setMethodType(pcl::SAC_RANSAC);
  seg.setDistanceThreshold(0.1);
  seg.setMaxIterations(1000);
  struct Found {
    Plane plane;
    Vector3d centroid;
  };
  std::vector<Found> found;
  // Most perpendicular triple whose centroids are near its corner.
  std::optional<std::array<Plane, 3>> best;
  std::optional<Vector3d> best_apex;
  auto select_triple = [&] {
    double best_score = 0.1;  // max |n_i . n_j| allowed (about 6 deg)
    for (std::size_t a = 0; a < found.size(); ++a) {
      for (std::size_t b = a + 1; b < found.size(); ++b) {
        for (std::size_t c = b + 1; c < found.size(); ++c) {
          const double score = std::max({std::abs(found[a].plane.n.dot(found[b].plane.n)),
                                         std::abs(found[a].plane.n.dot(found[c].plane.n)),
                                         std::abs(found[b].plane.n.dot(found[c].plane.n))});
          if (score >= best_score) continue;
          const std::array<Plane, 3> tri = {found[a].plane, found[b].plane, found[c].plane};
          const std::optional<Vector3d> apex = Intersect(tri);
          if (!apex) continue;
          if ((found[a].centroid - *apex).norm() > leg_mm ||
              (found[b].centroid - *apex).norm() > leg_mm ||
              (found[c].centroid - *apex).norm() > leg_mm) {
            continue;
          }
          best_score = score;
          best = tri;
          best_apex = apex;
        }
      }
    }
  };
  // Extract planes one after the other (largest first) until three of them form the
  // corner, at most 5 (a flange plate is usually the largest).
  const std::size_t min_plane = std::max<std::size_t>(50, cloud.size() / 100);
  for (int k = 0; k < 5 && rest->size() > min_plane && !best; ++k) {
    pcl::PointIndices::Ptr inliers(new pcl::PointIndices);
    pcl::ModelCoefficients coeff;
    seg.setInputCloud(rest);
    seg.segment(*inliers, coeff);
    if (inliers->indices.size() < min_plane) break;
    Vector3d n(coeff.values[0], coeff.values[1], coeff.values[2]);
    const double norm = n.norm();
    Vector3d c = Vector3d::Zero();
    for (int i : inliers->indices) {
      c += rest->points[static_cast<std::size_t>(i)].getVector3fMap().cast<double>();
    }
    c /= static_cast<double>(inliers->indices.size());
    found.push_back(Found{Plane{n / norm, -coeff.values[3] / norm}, c});
    if (found.size() >= 3) select_triple();
    if (best) break;
    pcl::ExtractIndices<pcl::PointXYZ> extract;
    extract.setInputCloud(rest);
    extract.setIndices(inliers);
    extract.setNegative(true);
    pcl::PointCloud<pcl::PointXYZ>::Ptr next(new pcl::PointCloud<pcl::PointXYZ>);
    extract.filter(*next);
    rest = next;
  }
  if (!best) return std::nullopt;
  // Double LS refit with inliers re-selected from the full cloud, twice.
  std::array<Plane, 3> planes = *best;
  Vector3d apex = *best_apex;
  double band = 0.3;
  for (int pass = 0; pass < 2; ++pass) {
    std::array<std::vector<std::size_t>, 3> sel;
    const double reach2 = (leg_mm + 1.0) * (leg_mm + 1.0);
    for (std::size_t i = 0; i < cloud.size(); ++i) {
      const Vector3d p = cloud.points[i].cast<double>();
      if ((p - apex).squaredNorm() > reach2) continue;
      int arg = -1;
      double dmin = band;
      for (int j = 0; j < 3; ++j) {
        const double d = std::abs(planes[static_cast<std::size_t>(j)].n.dot(p) -
                                  planes[static_cast<std::size_t>(j)].d);
        if (d < dmin) {
          dmin = d;
          arg = j;
        }
      }
      if (arg >= 0) sel[static_cast<std::size_t>(arg)].push_back(i);
    }
    for (int j = 0; j < 3; ++j) {
      if (sel[static_cast<std::size_t>(j)].size() < 3) return std::nullopt;
      planes[static_cast<std::size_t>(j)] =
          PcaPlane(cloud.points, sel[static_cast<std::size_t>(j)], apex);
    }
    const std::optional<Vector3d> next = Intersect(planes);
    if (!next) return std::nullopt;
    apex = *next;
    band = 0.1;
  }
  return apex;
}

struct Row {
  std::string name;
  std::vector<double> times_ms;
  std::vector<double> errors_um;
  int failures = 0;
};

double Median(std::vector<double> v) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

void PrintRow(const Row& r) {
  double mean = 0.0, sq = 0.0, mx = 0.0;
  for (double e : r.errors_um) {
    mean += e;
    mx = std::max(mx, e);
  }
  const double n = static_cast<double>(r.errors_um.size());
  mean /= std::max(1.0, n);
  for (double e : r.errors_um) sq += (e - mean) * (e - mean);
  const double sd = n > 1 ? std::sqrt(sq / (n - 1)) : 0.0;
  std::printf("  %-34s %10.1f ms   %8.3f +- %7.3f (max %8.3f) um   %d failed\n", r.name.c_str(),
              Median(r.times_ms), mean, sd, mx, r.failures);
}

}  // namespace

int main(int argc, char** argv) {
  bool quick = false;
  std::size_t only_points = 0;
  int only_seeds = 0;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--quick") == 0) {
      quick = true;
    } else if (std::strcmp(argv[i], "--points") == 0 && i + 1 < argc) {
      only_points = static_cast<std::size_t>(std::atoll(argv[++i]));
    } else if (std::strcmp(argv[i], "--seeds") == 0 && i + 1 < argc) {
      only_seeds = std::atoi(argv[++i]);
    } else {
      std::fprintf(stderr, "usage: feature_bench [--quick] [--points N] [--seeds N]\n");
      return 2;
    }
  }
  const CubeCornerJig jig;
  struct Config {
    std::size_t points;
    bool flange;
    int seeds;
  };
  std::vector<Config> configs = {
      {20000, false, 10}, {20000, true, 10}, {200000, false, 7}, {200000, true, 7}};
  if (!quick) {
    configs.push_back({1000000, false, 5});
    configs.push_back({1000000, true, 5});
  } else {
    for (Config& c : configs) c.seeds = 3;
  }
  if (only_points > 0) {
    configs = {{only_points, false, 5}, {only_points, true, 5}};
  }
  if (only_seeds > 0) {
    for (Config& c : configs) c.seeds = only_seeds;
  }
  std::printf(
      "feature_bench: apex error vs simulator truth; noise 0.02 mm, 5%% outliers; "
      "time = median over seeds (1 thread)\n");
  for (const Config& cfg : configs) {
    Row refined{"ours refined", {}, {}, 0};
    Row paper{"ours paper", {}, {}, 0};
    Row floor{"LS floor (true labels)", {}, {}, 0};
    Row pcl{"PCL RANSAC x3 + double refit x2", {}, {}, 0};
    std::size_t cloud_points = 0;
    for (int s = 1; s <= cfg.seeds; ++s) {
      std::mt19937_64 rng(static_cast<std::uint64_t>(s) * 31 + cfg.points);
      std::uniform_real_distribution<double> xy(-80.0, 80.0), z(650.0, 760.0), tilt(0.0, 25.0),
          spin(0.0, 360.0);
      const JigPose pose = calib::sim::FacingPose(Vector3d(xy(rng), xy(rng), z(rng)), tilt(rng),
                                                  spin(rng), static_cast<std::uint64_t>(s));
      calib::sim::ScanOptions so;
      so.target_points = cfg.points;
      so.noise_sigma_mm = 0.02;
      so.outlier_fraction = 0.05;
      so.flange_plate = cfg.flange;
      so.seed = static_cast<std::uint64_t>(s);
      absl::StatusOr<calib::sim::RenderedScan> scan = calib::sim::RenderScan(jig, {pose}, so);
      if (!scan.ok()) {
        std::fprintf(stderr, "render failed: %s\n", std::string(scan.status().message()).c_str());
        return 1;
      }
      cloud_points = scan->cloud.size();
      for (Row* row : {&refined, &paper}) {
        ApexOptions options;
        options.strategy = row == &refined ? ApexStrategy::kRefined : ApexStrategy::kPaper;
        options.seed = static_cast<std::uint64_t>(s);
        // The median of 3 runs on this scan (the machine is shared; the result is
        // deterministic, so the runs only differ in time).
        std::vector<double> runs;
        absl::StatusOr<calib::feature::ApexResult> r = absl::UnknownError("not run");
        for (int rep = 0; rep < 3; ++rep) {
          const double t0 = NowMs();
          r = calib::feature::EstimateApex(scan->cloud, options);
          runs.push_back(NowMs() - t0);
        }
        row->times_ms.push_back(Median(runs));
        if (r.ok()) {
          row->errors_um.push_back((r->apex_mm - pose.apex_mm).norm() * 1e3);
        } else {
          ++row->failures;
          std::fprintf(stderr, "  %s seed %d: %s\n", row->name.c_str(), s,
                       std::string(r.status().message()).c_str());
        }
      }
      {
        const double t0 = NowMs();
        const std::optional<Vector3d> a = LsFloor(*scan, pose.apex_mm);
        floor.times_ms.push_back(NowMs() - t0);
        if (a)
          floor.errors_um.push_back((*a - pose.apex_mm).norm() * 1e3);
        else
          ++floor.failures;
      }
      {
        const double t0 = NowMs();
        const std::optional<Vector3d> a = PclPeer(scan->cloud, jig.leg_length_mm);
        pcl.times_ms.push_back(NowMs() - t0);
        if (a)
          pcl.errors_um.push_back((*a - pose.apex_mm).norm() * 1e3);
        else
          ++pcl.failures;
      }
    }
    std::printf("\n%zu face points%s: cloud %zu points, %d seeds\n", cfg.points,
                cfg.flange ? " + flange" : "", cloud_points, cfg.seeds);
    for (const Row* r : {&refined, &paper, &floor, &pcl}) PrintRow(*r);
    std::printf("  speed ratio PCL / ours refined: %.1fx\n",
                Median(pcl.times_ms) / Median(refined.times_ms));
    std::fflush(stdout);
  }
  return 0;
}
