#include "calib/urdf/urdf_export.h"

#include <Eigen/Geometry>
#include <string>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "calib/base/file.h"
#include "calib/base/text.h"
#include "calib/base/units.h"

namespace calib::urdf {
namespace {

using Eigen::Isometry3d;
using Eigen::Vector3d;
using kinematics::Link;

std::string XmlEscape(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&apos;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

// The fixed part of a link's transform (the joint's motion, Rot_z(q) or Trans_z(q),
// comes first: Rot_z(theta + q) = Rot_z(q) Rot_z(theta), and Rot_z(theta) Trans_z(d + q) =
// Trans_z(q) Rot_z(theta) Trans_z(d)).
Isometry3d FixedPart(const Link& l) {
  Isometry3d t = Isometry3d::Identity();
  t.rotate(Eigen::AngleAxisd(l.theta_offset_deg * kDegToRad, Vector3d::UnitZ()));
  t.translate(Vector3d(0, 0, l.d_mm));
  t.translate(Vector3d(l.a_mm, 0, 0));
  t.rotate(Eigen::AngleAxisd(l.alpha_deg * kDegToRad, Vector3d::UnitX()));
  t.rotate(Eigen::AngleAxisd(l.beta_deg * kDegToRad, Vector3d::UnitY()));
  return t;
}

// <origin> of a transform in mm: URDF's metres and roll-pitch-yaw radians.
std::string Origin(const Isometry3d& t) {
  const Vector3d xyz = t.translation() / 1000.0;
  const Vector3d rpy = kinematics::RpyDegFromRotation(t.linear()) * kDegToRad;
  return absl::StrCat(
      "    <origin xyz=\"", base::RoundTripDecimal(xyz.x()), " ", base::RoundTripDecimal(xyz.y()),
      " ", base::RoundTripDecimal(xyz.z()), "\" rpy=\"", base::RoundTripDecimal(rpy.x()), " ",
      base::RoundTripDecimal(rpy.y()), " ", base::RoundTripDecimal(rpy.z()), "\"/>\n");
}

std::string LinkElement(const std::string& name) {
  return absl::StrCat("  <link name=\"", name, "\"/>\n");
}

}  // namespace

std::string ModelToUrdf(const kinematics::RobotModel& model) {
  std::string out = absl::StrCat(
      "<?xml version=\"1.0\"?>\n", "<!-- calib: D-H + beta model '", XmlEscape(model.name),
      "' (docs/kinematics.md, URDF export). Each jointI moves about / along its z axis; its "
      "origin is the fixed part of link I-1's transform. -->\n",
      "<robot name=\"", XmlEscape(model.name), "\">\n", LinkElement("base_link"));
  std::string parent = "base_link";
  Isometry3d origin = kinematics::BaseTransform(model);
  for (int i = 0; i < model.num_joints(); ++i) {
    const Link& l = model.links[static_cast<size_t>(i)];
    const std::string child = absl::StrCat("link", i + 1);
    absl::StrAppend(&out, LinkElement(child));
    absl::StrAppend(&out, "  <joint name=\"joint", i + 1, "\" type=\"",
                    l.prismatic() ? "prismatic" : "revolute", "\">\n", "    <parent link=\"",
                    parent, "\"/>\n    <child link=\"", child, "\"/>\n", Origin(origin),
                    "    <axis xyz=\"0 0 1\"/>\n");
    const double scale = l.prismatic() ? 1e-3 : kDegToRad;
    absl::StrAppend(&out, "    <limit lower=\"", base::RoundTripDecimal(l.joint_min() * scale),
                    "\" upper=\"", base::RoundTripDecimal(l.joint_max() * scale),
                    "\" effort=\"0\" velocity=\"0\"/>\n", "  </joint>\n");
    parent = child;
    origin = FixedPart(l);
  }
  Isometry3d tool = Isometry3d::Identity();
  tool.translation() = model.tool_mm;
  absl::StrAppend(&out, LinkElement("flange"), "  <joint name=\"flange\" type=\"fixed\">\n",
                  "    <parent link=\"", parent, "\"/>\n    <child link=\"flange\"/>\n",
                  Origin(origin), "  </joint>\n", LinkElement("tool"),
                  "  <joint name=\"tool\" type=\"fixed\">\n",
                  "    <parent link=\"flange\"/>\n    <child link=\"tool\"/>\n", Origin(tool),
                  "  </joint>\n</robot>\n");
  return out;
}

absl::Status SaveUrdf(const std::string& path, const kinematics::RobotModel& model) {
  return base::WriteStringToFile(path, ModelToUrdf(model));
}

}  // namespace calib::urdf
