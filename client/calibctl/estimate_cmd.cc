// calibctl estimate FILE [--json]: the jig apex of a scan file, offline (no server).
#include <chrono>
#include <iostream>
#include <string>

#include "absl/strings/str_format.h"
#include "calib/cloud/scan_io.h"
#include "calib/feature/apex.h"
#include "commands.h"
#include "feature_proto.h"
#include "output.h"

namespace calibctl {
namespace {

struct EstimateArgs {
  std::string file;
  bool json = false;
  std::string strategy = "refined";
  double leg_length_mm = 50.0;
  std::uint64_t seed = 1;
  std::string format;  // "" = from the extension
};

int RunEstimate(const EstimateArgs& args) {
  calib::cloud::ScanFormat format = calib::cloud::ScanFormat::kUnknown;
  if (!args.format.empty()) {
    format = calib::cloud::ScanFormatFromName(args.format);
    if (format == calib::cloud::ScanFormat::kUnknown) {
      return UsageError("--format must be ply, pcd or xyz, got '" + args.format + "'");
    }
  }
  absl::StatusOr<calib::feature::ApexStrategy> strategy =
      calib::feature::ParseApexStrategy(args.strategy);
  if (!strategy.ok()) return UsageError(std::string(strategy.status().message()));

  calib::cloud::CloudReport report;
  absl::StatusOr<calib::cloud::PointCloud> cloud =
      calib::cloud::ReadScan(args.file, {}, &report, format);
  if (!cloud.ok()) return Fail(cloud.status());

  calib::feature::ApexOptions options;
  options.strategy = *strategy;
  options.jig.leg_length_mm = args.leg_length_mm;
  options.seed = args.seed;
  const auto t0 = std::chrono::steady_clock::now();
  absl::StatusOr<calib::feature::ApexResult> result = calib::feature::EstimateApex(*cloud, options);
  const double ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  if (!result.ok()) return Fail(result.status());
  const calib::feature::ApexResult& r = *result;

  if (args.json) {
    PrintJson(ProtoJson(FeatureResultFromApex(r, ms)));
    return kExitOk;
  }

  std::cout << absl::StrFormat("scan      %s (%s, %d points, %d non-finite dropped)\n", args.file,
                               calib::cloud::ScanFormatName(report.format), report.points_in,
                               report.non_finite_dropped);
  std::cout << absl::StrFormat("apex_mm   %.4f %.4f %.4f\n", r.apex_mm.x(), r.apex_mm.y(),
                               r.apex_mm.z());
  Table faces({"face", "normal_x", "normal_y", "normal_z", "points", "rms_mm"});
  for (int f = 0; f < 3; ++f) {
    const auto& face = r.faces[f];
    faces.AddRow({std::to_string(f), Fixed(face.normal.x(), 6), Fixed(face.normal.y(), 6),
                  Fixed(face.normal.z(), 6), std::to_string(face.num_points),
                  Fixed(face.rms_residual_mm, 4)});
  }
  faces.Print(std::cout);
  std::cout << absl::StrFormat(
      "face angles %.3f %.3f %.3f deg (orthogonality error %.3f deg), condition %.3f\n",
      r.face_angles_deg[0], r.face_angles_deg[1], r.face_angles_deg[2], r.orthogonality_error_deg,
      r.condition_number);
  std::cout << absl::StrFormat("strategy %s, seed %d, %d points used, %d refine passes, %.1f ms\n",
                               calib::feature::ApexStrategyName(r.strategy), r.seed, r.points_used,
                               r.refine_iterations, ms);
  return kExitOk;
}

}  // namespace

void AddEstimateCommand(CLI::App& app, Context& ctx) {
  const auto est = AddSubcommand(app, "estimate",
                                 "estimate the jig apex of a scan file, offline (no server needed)",
                                 "FILE", &EstimateArgs::file, "scan file: .ply, .pcd, .xyz/.txt");
  est.cmd->add_flag("--json", est.args->json,
                    "print the calib.v1.FeatureResult as JSON (apex_mm, face_normals, figures)");
  est.cmd->add_option("--strategy", est.args->strategy, "refined | paper")->capture_default_str();
  est.cmd->add_option("--leg-length-mm", est.args->leg_length_mm, "jig edge length, mm")
      ->capture_default_str();
  est.cmd->add_option("--seed", est.args->seed, "seed of the estimator's sampling")
      ->capture_default_str();
  est.cmd->add_option("--format", est.args->format,
                      "ply | pcd | xyz (default: from the extension)");
  BindAction(est.cmd, ctx, [args = est.args] { return RunEstimate(*args); });
}

}  // namespace calibctl
