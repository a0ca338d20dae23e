// Random serial arms for property tests (FK, Jacobians, URDF round trips): each test
// draws models from its own seeded generator, so the same seed gives the same arms.
// Header-only.
#ifndef CALIB_TESTS_SUPPORT_RANDOM_ARM_H_
#define CALIB_TESTS_SUPPORT_RANDOM_ARM_H_

#include <random>
#include <string>

#include "calib/base/random.h"
#include "calib/kinematics/robot_model.h"

namespace calib::testing {

struct RandomArmOptions {
  std::string name = "random";
  // Chance that a joint is prismatic. 0 (all revolute) draws no joint types at all.
  double prismatic_probability = 0;
  // A random base transform (+-500 mm, +-170 deg per fixed-axis angle).
  bool random_base = false;
  // Finite joint limits, [-170, 190] deg and [-500, 700] mm, instead of the defaults.
  bool finite_limits = false;
};

// `n` links with a in +-400 mm, d in +-300 mm, alpha and theta offset in +-180 deg, beta in
// +-10 deg, and a tool point in a +-100 mm box; uniform draws in that order, per link.
inline kinematics::RobotModel RandomArm(std::mt19937_64& rng, int n,
                                        const RandomArmOptions& options = {}) {
  std::uniform_real_distribution<double> u(-1, 1);
  kinematics::RobotModel m;
  m.name = options.name;
  for (int i = 0; i < n; ++i) {
    kinematics::Link l;
    l.a_mm = 400 * u(rng);
    l.d_mm = 300 * u(rng);
    l.alpha_deg = 180 * u(rng);
    l.theta_offset_deg = 180 * u(rng);
    l.beta_deg = 10 * u(rng);
    const bool prismatic =
        options.prismatic_probability > 0 && u(rng) > 1 - 2 * options.prismatic_probability;
    if (prismatic) l.joint_type = kinematics::JointType::kPrismatic;
    if (options.finite_limits && prismatic) {
      l.joint_min_mm = -500;
      l.joint_max_mm = 700;
    } else if (options.finite_limits) {
      l.joint_min_deg = -170;
      l.joint_max_deg = 190;
    }
    m.links.push_back(l);
  }
  m.tool_mm = base::DrawVector3(u, rng) * 100;
  if (options.random_base) {
    m.base_xyz_mm = base::DrawVector3(u, rng) * 500;
    m.base_rpy_deg = base::DrawVector3(u, rng) * 170;
  }
  return m;
}

}  // namespace calib::testing

#endif  // CALIB_TESTS_SUPPORT_RANDOM_ARM_H_
