// calibctl simulate OUTDIR (a virtual RB5-850 cell's dataset) and calibctl demo (simulate,
// upload, calibrate and report against a running calibd).
#include <filesystem>
#include <iostream>
#include <iterator>
#include <optional>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "calib/sim/cell.h"
#include "calib/sim/dataset.h"
#include "commands.h"
#include "job_output.h"
#include "output.h"
#include "service_common.h"
#include "upload.h"

namespace calibctl {
namespace {

struct SimArgs {
  std::string out_dir;
  int poses = 64;
  std::uint64_t seed = 1;
  bool no_scans = false;
  double apex_noise_mm = 0.02;
  double scan_noise_mm = 0.02;
  double density = 4.0;
  std::optional<double> joint_noise_deg;  // default: 0.001 realistic, 0 with --ideal
  bool ideal = false;
  std::vector<std::string> without;  // realistic effects turned off (kEffects)
  int repeat_poses = 0;              // simulate only
  int repeats = 1;
  int markers = 0;  // simulate only: bracket markers 1..markers
  // demo
  std::string robot = "rb5-850";
  int parallel = 2;
  bool keep = false;
  bool json = false;
};

// The realistic cell's effects, each of which --without turns off (docs/simulator.md).
constexpr const char* kEffects[] = {
    "range-noise", "incidence-noise", "edges",         "mixed-pixels",
    "warp",        "jitter",          "encoder-noise", "elasticity"};

// The cell calibctl simulates: realistic (calib::sim::RealisticCellOptions) unless --ideal,
// less the effects named in --without.
calib::sim::CellOptions CellOptionsFor(const SimArgs& a) {
  calib::sim::CellOptions options =
      a.ideal ? calib::sim::CellOptions{} : calib::sim::RealisticCellOptions();
  calib::sim::ScanOptions& scan = options.scan;
  for (const std::string& effect : a.without) {
    if (effect == "range-noise") scan.noise_reference_range_mm = 0.0;
    if (effect == "incidence-noise") scan.noise_grows_with_incidence = false;
    if (effect == "edges") scan.edge_radius_mm = 0.0;
    if (effect == "mixed-pixels") scan.mixed_pixel_fraction = 0.0;
    if (effect == "warp") scan.warp_mm = 0.0;
    if (effect == "jitter") scan.scan_jitter_mm = 0.0;
    if (effect == "encoder-noise") options.joint_noise_deg = 0.0;
    if (effect == "elasticity") options.gravity_sag = {};
  }
  if (a.joint_noise_deg) options.joint_noise_deg = *a.joint_noise_deg;
  return options;
}

absl::StatusOr<calib::sim::VirtualCell> Simulate(const SimArgs& a) {
  calib::sim::CellOptions options = CellOptionsFor(a);
  options.num_poses = a.poses;
  options.seed = a.seed;
  options.apex_noise_mm = a.apex_noise_mm;
  options.repeat_poses = a.repeat_poses;
  options.repeats = a.repeats;
  options.render_scans = !a.no_scans;
  options.scan.noise_sigma_mm = a.scan_noise_mm;
  options.scan.density_pts_per_mm2 = a.density;
  options.scan.seed = a.seed;
  for (int m = 1; m <= a.markers; ++m) {
    options.marker_offsets_mm.push_back(calib::sim::BracketMarkerTrueMm(m));
  }
  return calib::sim::SimulateCell(options);
}

int RunSimulate(const SimArgs& a, const Context& ctx) {
  if (a.markers > 0 && !a.no_scans) {
    return Fail(absl::InvalidArgumentError(
        "--markers needs --no-scans: the markers are measured points (points.csv), and a "
        "scan upload carries none"));
  }
  const absl::Time t0 = absl::Now();
  absl::StatusOr<calib::sim::VirtualCell> cell = Simulate(a);
  if (!cell.ok()) return Fail(cell.status());
  if (absl::Status s = calib::sim::WriteCellDataset(a.out_dir, *cell, !a.no_scans); !s.ok()) {
    return Fail(s);
  }
  std::size_t points = 0;
  for (const auto& p : cell->poses) points += p.scan ? p.scan->cloud.size() : 0;
  if (!ctx.quiet) {
    std::cerr << absl::StrFormat(
        "simulated %s %s cell (true arm %s): %d poses%s in %.1f s -> %s\n",
        a.ideal ? "ideal" : (a.without.empty() ? "realistic" : "realistic (some effects off)"),
        cell->nominal.name, cell->true_model.name, cell->poses.size(),
        a.no_scans ? " (measured apexes only)" : absl::StrCat(", ", points, " scan points"),
        absl::ToDoubleSeconds(absl::Now() - t0), a.out_dir);
    if (a.markers > 0) {
      std::string flags;
      for (int m = 1; m <= a.markers; ++m) {
        const Eigen::Vector3d t = calib::sim::BracketMarkerNominalMm(m);
        absl::StrAppend(&flags, " --marker-offset-mm ", t.x(), ",", t.y(), ",", t.z());
      }
      std::cerr << absl::StrFormat(
          "markers 1..%d of the simulated bracket are in points.csv (their true offsets are "
          "off the drawing's by 0.3-0.8 mm); calibrate with the drawing's:%s\n",
          a.markers, flags);
    }
  }
  std::cout << a.out_dir << "\n";
  return kExitOk;
}

int RunDemo(const SimArgs& a, const Context& ctx) {
  std::string dir = a.out_dir;
  bool remove = false;
  if (dir.empty()) {
    dir = (std::filesystem::temp_directory_path() /
           absl::StrCat("calibctl-demo-", absl::ToUnixMicros(absl::Now())))
              .string();
    remove = !a.keep;
  }
  struct Cleanup {
    std::string dir;
    bool on;
    ~Cleanup() {
      std::error_code ec;
      if (on) std::filesystem::remove_all(dir, ec);
    }
  } cleanup{dir, remove};

  absl::StatusOr<calib::client::Client> client = ConnectClient(ctx);
  if (!client.ok()) return Fail(client.status());
  std::cerr << "1/4 simulating the " << (a.ideal ? "ideal" : "realistic") << " virtual cell ("
            << a.poses << " poses, rendered scans)\n";
  SimArgs sim = a;
  sim.out_dir = dir;
  Context quiet = ctx;
  if (int rc = RunSimulate(sim, quiet); rc != kExitOk) return rc;
  absl::StatusOr<std::vector<calib::dataset::CaptureSource>> dataset =
      calib::dataset::ReadCaptureSources(dir);
  if (!dataset.ok()) return Fail(dataset.status());

  std::cerr << "2/4 uploading to calibd at " << ctx.server << "\n";
  absl::StatusOr<calib::v1::Session> session = client->CreateSession(a.robot, "calibctl demo", 0.0);
  if (!session.ok()) return Fail(session.status());
  absl::StatusOr<UploadSummary> summary =
      UploadDataset(*client, session->session_id(), *dataset, a.parallel, !ctx.quiet);
  if (!summary.ok()) return Fail(summary.status());
  PrintUploadSummary(session->session_id(), *summary, std::cerr);

  std::cerr << "3/4 calibrating\n";
  absl::StatusOr<calib::v1::Job> job = client->SubmitCalibration(session->session_id());
  if (!job.ok()) return Fail(job.status());
  absl::StatusOr<calib::v1::Job> done = client->Wait(job->job_id(), ProgressPrinter(ctx.quiet));
  if (!done.ok()) return Fail(done.status());
  if (done->state() != calib::v1::JOB_STATE_SUCCEEDED) return JobExit(*done);

  std::cerr << "4/4 result of job " << done->job_id() << "\n";
  if (a.json) {
    PrintJson(JobJson(*done));
  } else {
    std::cout << absl::StrFormat(
        "session %s, job %s: %d scans uploaded (%d accepted) in %.1f s\n\n", session->session_id(),
        done->job_id(), summary->total, summary->accepted, summary->seconds);
    return PrintResultTables(done->result(), std::cout, dir + "/truth/true_model.yaml");
  }
  return kExitOk;
}

void AddSimOptions(CLI::App* cmd, SimArgs& a) {
  cmd->add_option("--poses", a.poses, "number of poses")
      ->check(CLI::Range(6, 1000))
      ->capture_default_str();
  cmd->add_option("--seed", a.seed, "seed of the simulation")->capture_default_str();
  cmd->add_flag("--no-scans", a.no_scans, "no rendered scans: measured apexes only");
  cmd->add_option("--apex-noise-mm", a.apex_noise_mm, "noise of the measured apexes, mm")
      ->capture_default_str();
  cmd->add_option("--scan-noise-mm", a.scan_noise_mm,
                  "scanner noise along the ray, mm (realistic: at 700 mm and normal incidence)")
      ->capture_default_str();
  cmd->add_option("--density", a.density, "scan density, points per mm^2")->capture_default_str();
  cmd->add_option("--joint-noise-deg", a.joint_noise_deg,
                  "encoder noise, deg (default 0.001; 0 with --ideal)");
  cmd->add_flag(
      "--ideal", a.ideal,
      "the ideal cell: exact joints, a rigid arm, constant scan noise, sharp edges, no jitter, no "
      "mixed pixels, no warp (the behaviour before the realistic cell)");
  cmd->add_option("--without", a.without,
                  "realistic effects to turn off (repeatable): range-noise, incidence-noise, "
                  "edges, mixed-pixels, warp, jitter, encoder-noise, elasticity")
      ->check(CLI::IsMember(std::vector<std::string>(std::begin(kEffects), std::end(kEffects))))
      ->excludes("--ideal");
}

}  // namespace

void AddSimulateCommands(CLI::App& app, Context& ctx) {
  const auto sim = AddSubcommand(
      app, "simulate", "write the dataset of a virtual RB5-850 cell (rendered scans + truth)",
      "OUTDIR", &SimArgs::out_dir, "output directory");
  AddSimOptions(sim.cmd, *sim.args);
  sim.cmd
      ->add_option("--repeat-poses", sim.args->repeat_poses,
                   "measure the first K poses repeatedly (verification: ISO 9283 RP / AP; such a "
                   "session is for calibctl verify, calibrate refuses repeated poses)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  sim.cmd
      ->add_option("--markers", sim.args->markers,
                   "with --no-scans: also measure markers 1..N of a bracket on the flange "
                   "(points.csv marker column; N <= 4); prints the nominal offsets to "
                   "calibrate with")
      ->check(CLI::Range(0, 4));
  sim.cmd
      ->add_option("--repeats", sim.args->repeats,
                   "measurements of each repeated pose (extra pose ids after --poses)")
      ->check(CLI::Range(1, 1000))
      ->capture_default_str();
  BindAction(sim.cmd, ctx, [&ctx, a = sim.args] { return RunSimulate(*a, ctx); });

  CLI::App* demo = app.add_subcommand(
      "demo", "simulate a cell, upload it to calibd, calibrate and print the result");
  demo->add_option("--dir", sim.args->out_dir, "dataset directory (default: a temporary one)");
  demo->add_flag("--keep", sim.args->keep, "keep the temporary dataset directory");
  demo->add_option("--robot", sim.args->robot, "robot model of the session")->capture_default_str();
  demo->add_option("-j,--parallel", sim.args->parallel, "concurrent uploads")
      ->capture_default_str();
  demo->add_flag("--json", sim.args->json, "print the finished job as JSON");
  AddSimOptions(demo, *sim.args);
  BindAction(demo, ctx, [&ctx, a = sim.args] { return RunDemo(*a, ctx); });
}

}  // namespace calibctl
