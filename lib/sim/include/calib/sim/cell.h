// calib::sim virtual cell: a simulated calibration cell with ground truth (method.md 1, 4.1).
//
// The cell has
//   - a "true" arm: by default the paper's identified RB5-850 (preset "rb5-850-table3"),
//     while the controller (and the calibration) assume the nominal arm ("rb5-850");
//   - a scanner placed as in the paper: it looks at the jig from `working_distance_mm`
//     (700 mm) along the jig's symmetry axis at the home configuration; scanner frame:
//     origin at the scanner, +z the viewing direction (calib/sim/scanner.h);
//   - the cube-corner jig on the flange: its apex is the model's tool point (tool_mm) and its
//     orientation in the flange frame is `flange_to_jig` (default: the shortest-arc rotation
//     taking the jig's symmetry axis (1,1,1)/sqrt(3), apex -> base, onto the flange's +z, so
//     with the paper's tool_z < 0 the apex points away from the flange, towards the scanner);
//   - a seeded pose generator: per pose it draws an apex target uniformly in the field box
//     (lateral +-field_mm/2 * field_fill, depth +-depth_range_mm/2 around the working
//     distance) and a jig orientation that faces the scanner (FacingPose with a tilt up to
//     max_tilt_deg and a spin in +-max_spin_deg), solves the inverse kinematics of the
//     NOMINAL arm from the home configuration (damped Newton), and keeps the pose only if it
//     is within the joint limits, not near a singularity, the TRUE apex is in the field and
//     all three faces are seen at less than max_face_angle_deg from their normals;
//   - measurement noise: the reported joints are the commanded (motor-side) joints plus
//     Gaussian encoder noise (joint_noise_deg); the measured apex is the true apex (scanner
//     frame) plus isotropic Gaussian noise (apex_noise_mm per axis) moved by the scanner's
//     warp (scan.warp_mm); optionally a rendered scan of the jig at its true pose
//     (render_scans; calib::sim::RenderScan) per pose;
//   - errors beyond geometry: with gravity_sag enabled the arm's joints sag under gravity
//     (calib/sim/elasticity.h): the true arm stands at the sagged joints of the commanded
//     ones, which neither the controller nor the calibration model knows.
// CellOptions{} is the ideal cell (exact joints, a rigid arm, the ideal scanner);
// RealisticCellOptions() adds what real cells have (docs/simulator.md).
// Everything is deterministic for a given seed.
#ifndef CALIB_SIM_CELL_H_
#define CALIB_SIM_CELL_H_

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "calib/feature/jig.h"
#include "calib/kinematics/robot_model.h"
#include "calib/sim/elasticity.h"
#include "calib/sim/scanner.h"

namespace calib::sim {

struct CellOptions {
  // Empty models mean the defaults: nominal = preset "rb5-850", true = "rb5-850-table3".
  kinematics::RobotModel nominal;
  kinematics::RobotModel true_model;

  // Home configuration (the IK seed; defines the scanner placement). Empty: the RB5-850
  // home (0, 0, 80, 105, -90, 0) deg, the tool pointing forward at about (558, -111, 536) mm.
  std::vector<double> home_joints_deg;

  // Scanner placement. If set, used as is (maps base coordinates to scanner coordinates);
  // otherwise computed from the home configuration and working_distance_mm.
  std::optional<Eigen::Isometry3d> scanner_from_base;
  double working_distance_mm = 700.0;
  double field_mm = 450.0;        // lateral field of view (square)
  double field_fill = 0.8;        // fraction of the field used for apex targets
  double depth_range_mm = 200.0;  // apex depth range around the working distance

  // Jig orientation.
  Eigen::Matrix3d flange_to_jig = Eigen::Matrix3d::Zero();  // zero: the default above
  double max_tilt_deg = 20.0;
  double max_spin_deg = 90.0;
  double max_face_angle_deg = 80.0;  // a face seen more obliquely than this: pose rejected

  int num_poses = 64;
  // Repeated poses (verification, ISO 9283 repeatability): the first `repeat_poses` poses
  // are measured `repeats` times each. The extra measurements follow the num_poses poses
  // (pose ids num_poses + 1, ...; pose by pose, then repeat by repeat), with the same true
  // and reported joints (the arm returns exactly: the spread is the measurement's) and new
  // apex noise and scan noise, drawn from their own random stream, so the first num_poses
  // poses are the same with and without repeats. 0 / 1: none.
  int repeat_poses = 0;
  int repeats = 1;
  double joint_noise_deg = 0.0;
  double apex_noise_mm = 0.02;
  // Further markers on the flange (a tracker with several reflectors): their TRUE offsets
  // in the true arm's flange frame, mm; each pose then has these markers measured too,
  // with apex_noise_mm per axis drawn from a stream of their own (the rest of the cell is
  // the same with and without markers). At most 16.
  std::vector<Eigen::Vector3d> marker_offsets_mm;
  // Joint elasticity under gravity of the TRUE arm (empty compliance: rigid).
  GravitySag gravity_sag;

  bool render_scans = false;
  feature::CubeCornerJig jig;
  ScanOptions scan;  // its seed is combined with the pose index

  std::uint64_t seed = 1;

  // InvalidArgument naming the field.
  absl::Status Validate() const;
};

// The realistic cell of calibctl simulate / demo: CellOptions{} with 0.001 deg encoder
// noise, the RB5-850's gravity sag (Rb5_850GravitySag()) and the realistic scanner
// (RealisticScanOptions()). Each effect has its own switch in the options.
CellOptions RealisticCellOptions();

struct CellPose {
  std::int32_t pose_id = 0;             // 1, 2, ... (in dataset files "p001", "p002", ...)
  std::vector<double> true_joints_deg;  // where the arm really is (link side, sagged)
  std::vector<double> joints_deg;       // what the controller reports (with encoder noise)
  Eigen::Vector3d true_apex_mm;         // scanner frame
  Eigen::Vector3d measured_apex_mm;     // true + noise
  // Markers 1, 2, ... (CellOptions::marker_offsets_mm), scanner frame: true, and true +
  // apex_noise_mm per axis (no scanner warp: a tracker's markers).
  std::vector<Eigen::Vector3d> true_markers_mm;
  std::vector<Eigen::Vector3d> measured_markers_mm;
  feature::JigPose true_jig_pose;    // scanner frame
  std::optional<RenderedScan> scan;  // when render_scans
};

struct VirtualCell {
  kinematics::RobotModel nominal;
  kinematics::RobotModel true_model;
  Eigen::Isometry3d scanner_from_base = Eigen::Isometry3d::Identity();
  Eigen::Matrix3d flange_to_jig = Eigen::Matrix3d::Identity();
  std::vector<CellPose> poses;
  int rejected_candidates = 0;  // pose candidates the generator discarded
};

// Simulates the cell. Errors: InvalidArgument for bad options (or models whose joint counts
// differ); FailedPrecondition when the generator cannot find num_poses valid poses (the
// message says how many it found in how many tries: widen the field or the tilt).
absl::StatusOr<VirtualCell> SimulateCell(const CellOptions& options);

// The default flange -> jig rotation (see the file comment).
Eigen::Matrix3d DefaultFlangeToJig();

// A bracket of up to 4 markers for examples and tests: marker m's nominal offset on the
// flange (mm; m in [1, 4]) and where the simulated bracket really has it (the nominal plus
// a fixed error of 0.3-0.8 mm, as a part machined to a drawing).
Eigen::Vector3d BracketMarkerNominalMm(int marker);
Eigen::Vector3d BracketMarkerTrueMm(int marker);

}  // namespace calib::sim

#endif  // CALIB_SIM_CELL_H_
