// The URDF's own transform chain, computed from urdfdom's joint origins and axes: the
// independent reference that the URDF import and export tests compare calib's FK with.
// Header-only; a test that includes it links urdfdom (${urdfdom_LIBRARIES}).
#ifndef CALIB_TESTS_SUPPORT_URDF_CHAIN_H_
#define CALIB_TESTS_SUPPORT_URDF_CHAIN_H_

#include <urdf_model/joint.h>
#include <urdf_model/link.h>
#include <urdf_model/model.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cstddef>
#include <numbers>
#include <string>
#include <vector>

namespace calib::testing {

// Every joint of `model` from link `base` down to link `tip`, in order from the base
// (fixed joints included). Empty when `tip` is unknown; the whole path to the root when
// `base` is not above `tip`.
inline std::vector<::urdf::JointConstSharedPtr> UrdfJoints(const ::urdf::ModelInterface& model,
                                                           const std::string& base,
                                                           const std::string& tip) {
  std::vector<::urdf::JointConstSharedPtr> joints;
  for (auto l = model.getLink(tip); l != nullptr && l->name != base; l = l->getParent()) {
    joints.push_back(l->parent_joint);
  }
  std::reverse(joints.begin(), joints.end());
  return joints;
}

// The tip pose in mm, URDF semantics: child = parent * origin * motion(axis, q). `q` holds
// one value per moving joint in order, in the model's units (deg for revolute and
// continuous joints, mm for prismatic ones), converted to URDF's here.
inline Eigen::Isometry3d UrdfChainPose(const std::vector<::urdf::JointConstSharedPtr>& joints,
                                       const std::vector<double>& q) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  std::size_t k = 0;
  for (const auto& j : joints) {
    const ::urdf::Pose& p = j->parent_to_joint_origin_transform;
    Eigen::Isometry3d o = Eigen::Isometry3d::Identity();
    o.translation() = Eigen::Vector3d(p.position.x, p.position.y, p.position.z) * 1000.0;
    o.linear() = Eigen::Quaterniond(p.rotation.w, p.rotation.x, p.rotation.y, p.rotation.z)
                     .normalized()
                     .toRotationMatrix();
    t = t * o;
    const Eigen::Vector3d axis = Eigen::Vector3d(j->axis.x, j->axis.y, j->axis.z).normalized();
    if (j->type == ::urdf::Joint::PRISMATIC) {
      t.translate(axis * q[k++]);
    } else if (j->type == ::urdf::Joint::REVOLUTE || j->type == ::urdf::Joint::CONTINUOUS) {
      t.rotate(Eigen::AngleAxisd(q[k++] * std::numbers::pi / 180.0, axis));
    }
  }
  return t;
}

}  // namespace calib::testing

#endif  // CALIB_TESTS_SUPPORT_URDF_CHAIN_H_
