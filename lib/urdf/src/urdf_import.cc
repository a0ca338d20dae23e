#include "calib/urdf/urdf_import.h"

#include <console_bridge/console.h>
#include <urdf_model/joint.h>
#include <urdf_model/link.h>
#include <urdf_model/model.h>
#include <urdf_parser/urdf_parser.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <mutex>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "calib/base/file.h"
#include "calib/base/status_macros.h"
#include "calib/base/text.h"
#include "calib/base/units.h"

namespace calib::urdf {
namespace {

using Eigen::Isometry3d;
using Eigen::Matrix3d;
using Eigen::Vector3d;
using kinematics::JointType;
using kinematics::Link;
using kinematics::RobotModel;

constexpr double kMetreToMm = 1000.0;
// Consecutive axes closer to parallel than this use Hayati's beta (d = 0) instead of the
// common normal, whose foot runs away as the axes become parallel.
const double kParallelSin = std::sin(1.0 * kDegToRad);

// urdfdom reports parse errors through console_bridge (a process-wide output handler);
// the collector keeps them for the status message instead of printing them. The handler
// is process-wide, so parses are serialised.
class ErrorCollector : public console_bridge::OutputHandler {
 public:
  void log(const std::string& text, console_bridge::LogLevel level, const char* /*filename*/,
           int /*line*/) override {
    if (level >= console_bridge::CONSOLE_BRIDGE_LOG_ERROR && errors.size() < 4) {
      errors.push_back(text);
    }
  }
  std::vector<std::string> errors;
};

absl::StatusOr<::urdf::ModelInterfaceSharedPtr> Parse(std::string_view xml) {
  static std::mutex mu;
  std::lock_guard<std::mutex> lock(mu);
  ErrorCollector collector;
  console_bridge::useOutputHandler(&collector);
  ::urdf::ModelInterfaceSharedPtr model;
  std::string thrown;
  try {
    model = ::urdf::parseURDF(std::string(xml));
  } catch (const std::exception& e) {
    thrown = e.what();
  }
  console_bridge::restorePreviousOutputHandler();
  if (model != nullptr) return model;
  std::vector<std::string> why = collector.errors;
  if (!thrown.empty()) why.push_back(thrown);
  for (std::string& w : why) w = base::QuoteForMessage(w);
  return absl::InvalidArgumentError(
      absl::StrCat("the URDF does not parse: ",
                   why.empty() ? "urdfdom gave no reason" : absl::StrJoin(why, "; ")));
}

Isometry3d PoseOf(const ::urdf::Pose& p) {
  Isometry3d t = Isometry3d::Identity();
  t.linear() = Eigen::Quaterniond(p.rotation.w, p.rotation.x, p.rotation.y, p.rotation.z)
                   .normalized()
                   .toRotationMatrix();
  t.translation() = Vector3d(p.position.x, p.position.y, p.position.z) * kMetreToMm;
  return t;
}

std::string Quoted(const std::string& s) {
  return absl::StrCat("'", base::QuoteForMessage(s), "'");
}

std::string KnownLinks(const ::urdf::ModelInterface& m) {
  std::vector<::urdf::LinkSharedPtr> links;
  m.getLinks(links);
  std::vector<std::string> names;
  for (const auto& l : links) {
    if (names.size() == 12) {
      names.push_back(absl::StrCat("and ", links.size() - 12, " more"));
      break;
    }
    names.push_back(base::QuoteForMessage(l->name));
  }
  return absl::StrJoin(names, ", ");
}

// Signed angle from a to b about axis (a, b perpendicular to the unit axis).
double AngleAbout(const Vector3d& a, const Vector3d& b, const Vector3d& axis) {
  return std::atan2(a.cross(b).dot(axis), a.dot(b));
}

// A moving joint of the chain at q = 0, in the base link frame.
struct Axis {
  std::string name;
  JointType type = JointType::kRevolute;
  Vector3d point;           // on the axis, mm
  Vector3d direction;       // unit
  double min = 0, max = 0;  // deg or mm
};

// The D-H frame in the base link frame while the chain is built.
struct Frame {
  Vector3d o, x, z;
};

// Link i from frame i-1 (z = this joint's axis) to a frame on the next axis.
Link LinkToNextAxis(const Frame& f, const Axis& next, Frame* out) {
  Link l;
  const Vector3d& u = next.direction;
  const Vector3d c = f.z.cross(u);
  if (c.norm() > kParallelSin) {
    // Common normal of two skew or intersecting lines.
    const Vector3d w0 = f.o - next.point;
    const double b = f.z.dot(u), d = f.z.dot(w0), e = u.dot(w0);
    const double denom = 1.0 - b * b;
    const double t = (b * e - d) / denom;
    const double s = (e - b * d) / denom;
    const Vector3d c1 = f.o + t * f.z;
    const Vector3d c2 = next.point + s * u;
    const Vector3d v = c2 - c1;
    Vector3d x_new = v.norm() > 1e-9 ? Vector3d(v.normalized()) : Vector3d(c.normalized());
    if (v.norm() <= 1e-9 && x_new.dot(f.x) < 0) x_new = -x_new;  // intersecting: keep theta small
    l.d_mm = t;
    l.theta_offset_deg = AngleAbout(f.x, x_new, f.z) * kRadToDeg;
    l.a_mm = v.dot(x_new);
    l.alpha_deg = AngleAbout(f.z, u, x_new) * kRadToDeg;
    out->o = c1 + l.a_mm * x_new;
    out->x = x_new;
    out->z = u;
    return l;
  }
  // Nearly parallel (Hayati): the next origin where the next axis crosses the plane
  // through o normal to z; alpha and beta turn z onto the next axis.
  const double s = (f.o - next.point).dot(f.z) / u.dot(f.z);
  const Vector3d o_new = next.point + s * u;
  const Vector3d v = o_new - f.o;
  const Vector3d x1 = v.norm() > 1e-9 ? Vector3d(v.normalized()) : f.x;
  const Vector3d y1 = f.z.cross(x1);
  l.theta_offset_deg = AngleAbout(f.x, x1, f.z) * kRadToDeg;
  l.a_mm = v.dot(x1);
  // Rot_x(alpha) Rot_y(beta) e_z = (sin b, -sin a cos b, cos a cos b) in (x1, y1, z).
  const double beta = std::asin(std::clamp(u.dot(x1), -1.0, 1.0));
  const double alpha = std::atan2(-u.dot(y1), u.dot(f.z));
  l.alpha_deg = alpha * kRadToDeg;
  l.beta_deg = beta * kRadToDeg;
  const Matrix3d r_mid = (Matrix3d() << x1, y1, f.z).finished();
  const Matrix3d r = r_mid * Eigen::AngleAxisd(alpha, Vector3d::UnitX()).toRotationMatrix() *
                     Eigen::AngleAxisd(beta, Vector3d::UnitY()).toRotationMatrix();
  out->o = o_new;
  out->x = r.col(0);
  out->z = r.col(2);
  return l;
}

// The last link: from frame n-1 to the flange on the last axis, z along the tip's z.
Link LinkToFlange(const Frame& f, const Isometry3d& tip, Matrix3d* r_out, Vector3d* o_out) {
  Link l;
  const Vector3d p = tip.translation();
  const Vector3d zt = tip.linear().col(2);
  l.d_mm = (p - f.o).dot(f.z);
  const Vector3d o = f.o + l.d_mm * f.z;
  Vector3d x_new;
  if (f.z.cross(zt).norm() > 1e-9) {
    x_new = f.z.cross(zt).normalized();
  } else {
    const Vector3d xt = tip.linear().col(0);
    x_new = (xt - xt.dot(f.z) * f.z).normalized();
  }
  l.theta_offset_deg = AngleAbout(f.x, x_new, f.z) * kRadToDeg;
  l.alpha_deg = AngleAbout(f.z, zt, x_new) * kRadToDeg;
  const Matrix3d r =
      (Matrix3d() << x_new, f.z.cross(x_new), f.z).finished() *
      Eigen::AngleAxisd(l.alpha_deg * kDegToRad, Vector3d::UnitX()).toRotationMatrix();
  *r_out = r;
  *o_out = o;
  return l;
}

absl::StatusOr<Axis> AxisOf(const ::urdf::Joint& j, const Isometry3d& joint_frame,
                            const std::string& parent, const std::string& child) {
  const std::string what =
      absl::StrCat("joint ", Quoted(j.name), " (", Quoted(parent), " -> ", Quoted(child), ")");
  Axis a;
  a.name = j.name;
  switch (j.type) {
    case ::urdf::Joint::REVOLUTE:
    case ::urdf::Joint::CONTINUOUS:
      a.type = JointType::kRevolute;
      break;
    case ::urdf::Joint::PRISMATIC:
      a.type = JointType::kPrismatic;
      break;
    case ::urdf::Joint::FLOATING:
      return absl::InvalidArgumentError(
          absl::StrCat(what,
                       " is floating: only revolute, continuous, prismatic and fixed joints form a "
                       "serial arm"));
    case ::urdf::Joint::PLANAR:
      return absl::InvalidArgumentError(
          absl::StrCat(what,
                       " is planar: only revolute, continuous, prismatic and fixed joints form a "
                       "serial arm"));
    default:
      return absl::InvalidArgumentError(absl::StrCat(what, " has an unknown type"));
  }
  if (j.mimic != nullptr) {
    return absl::InvalidArgumentError(absl::StrCat(
        what, " mimics joint ", Quoted(j.mimic->joint_name),
        ": coupled joints are not supported (the model has one independent value per joint)"));
  }
  const Vector3d axis(j.axis.x, j.axis.y, j.axis.z);
  if (!(axis.norm() > 1e-12) || !axis.allFinite()) {
    return absl::InvalidArgumentError(absl::StrCat(what, " has a zero axis"));
  }
  a.point = joint_frame.translation();
  a.direction = joint_frame.linear() * axis.normalized();
  if (j.type == ::urdf::Joint::CONTINUOUS) {
    a.min = -360;
    a.max = 360;
  } else if (j.limits == nullptr) {
    return absl::InvalidArgumentError(absl::StrCat(what, " has no <limit>"));
  } else {
    const double scale = a.type == JointType::kPrismatic ? kMetreToMm : kRadToDeg;
    a.min = j.limits->lower * scale;
    a.max = j.limits->upper * scale;
    if (a.type == JointType::kRevolute && a.min == 0 && a.max == 0) {
      // urdfdom's default for an omitted lower/upper: treat as unlimited, like continuous.
      a.min = -360;
      a.max = 360;
    }
  }
  return a;
}

}  // namespace

absl::StatusOr<RobotModel> ModelFromUrdf(std::string_view urdf_xml, std::string_view base_link,
                                         std::string_view tip_link) {
  if (base_link.empty() || tip_link.empty()) {
    return absl::InvalidArgumentError(
        "the URDF chain needs a base link and a tip link (calibctl: --base LINK --tip LINK)");
  }
  ASSIGN_OR_RETURN(const ::urdf::ModelInterfaceSharedPtr urdf, Parse(urdf_xml));
  const std::string base_name(base_link), tip_name(tip_link);
  const ::urdf::LinkConstSharedPtr base = urdf->getLink(base_name);
  const ::urdf::LinkConstSharedPtr tip = urdf->getLink(tip_name);
  for (const auto& [link, name, role] :
       {std::tuple{base, base_name, "base"}, std::tuple{tip, tip_name, "tip"}}) {
    if (link == nullptr) {
      return absl::InvalidArgumentError(absl::StrCat("the URDF has no link ", Quoted(name),
                                                     " (the ", role,
                                                     " link; its links: ", KnownLinks(*urdf), ")"));
    }
  }
  // Joints from the tip up to the base.
  std::vector<::urdf::JointConstSharedPtr> chain;
  for (::urdf::LinkConstSharedPtr l = tip; l->name != base_name;) {
    const ::urdf::LinkConstSharedPtr parent = l->getParent();
    if (l->parent_joint == nullptr || parent == nullptr) {
      return absl::InvalidArgumentError(
          absl::StrCat("link ", Quoted(base_name), " is not an ancestor of link ", Quoted(tip_name),
                       " in the URDF (going up from the tip ends at the root link ",
                       Quoted(l->name), "): there is no serial chain from the base to the tip"));
    }
    chain.push_back(l->parent_joint);
    l = parent;
  }
  std::reverse(chain.begin(), chain.end());

  // Walk at q = 0 in the base link frame.
  std::vector<Axis> axes;
  Isometry3d frame = Isometry3d::Identity();
  for (const ::urdf::JointConstSharedPtr& j : chain) {
    frame = frame * PoseOf(j->parent_to_joint_origin_transform);
    if (j->type == ::urdf::Joint::FIXED) continue;
    ASSIGN_OR_RETURN(Axis a, AxisOf(*j, frame, j->parent_link_name, j->child_link_name));
    axes.push_back(std::move(a));
  }
  const Isometry3d tip_pose = frame;
  if (axes.empty()) {
    return absl::InvalidArgumentError(absl::StrCat("the URDF chain from ", Quoted(base_name),
                                                   " to ", Quoted(tip_name),
                                                   " has no moving joint"));
  }
  if (axes.size() > 12) {
    return absl::InvalidArgumentError(absl::StrCat("the URDF chain from ", Quoted(base_name),
                                                   " to ", Quoted(tip_name), " has ", axes.size(),
                                                   " moving joints; the model holds at most 12"));
  }

  RobotModel model;
  model.name = urdf->getName();
  // Frame 0: on joint 1's axis, at the foot of the base origin; x from the base x axis.
  Frame f;
  f.z = axes[0].direction;
  f.o = axes[0].point - axes[0].point.dot(f.z) * f.z;
  Vector3d x0 = Vector3d::UnitX() - f.z.x() * f.z;
  if (x0.norm() < 0.1) x0 = Vector3d::UnitY() - f.z.y() * f.z;
  f.x = x0.normalized();
  const Matrix3d r0 = (Matrix3d() << f.x, f.z.cross(f.x), f.z).finished();
  if ((r0 - Matrix3d::Identity()).norm() > 1e-12 || f.o.norm() > 1e-9) {
    model.base_xyz_mm = f.o;
    model.base_rpy_deg = kinematics::RpyDegFromRotation(r0);
  }
  for (size_t i = 0; i < axes.size(); ++i) {
    Link l;
    if (i + 1 < axes.size()) {
      Frame next;
      l = LinkToNextAxis(f, axes[i + 1], &next);
      f = next;
    } else {
      Matrix3d r;
      Vector3d o;
      l = LinkToFlange(f, tip_pose, &r, &o);
      model.tool_mm = r.transpose() * (tip_pose.translation() - o);
    }
    l.joint_type = axes[i].type;
    if (l.prismatic()) {
      l.joint_min_mm = axes[i].min;
      l.joint_max_mm = axes[i].max;
    } else {
      l.joint_min_deg = axes[i].min;
      l.joint_max_deg = axes[i].max;
    }
    model.links.push_back(l);
  }
  if (absl::Status s = model.Validate(); !s.ok()) {
    return absl::InvalidArgumentError(absl::StrCat("the URDF chain from ", Quoted(base_name),
                                                   " to ", Quoted(tip_name),
                                                   " gives no valid model: ", s.message()));
  }
  return model;
}

absl::StatusOr<RobotModel> LoadUrdfModel(const std::string& path, std::string_view base_link,
                                         std::string_view tip_link) {
  ASSIGN_OR_RETURN(const std::string text, base::ReadFileToString(path, "URDF file"));
  absl::StatusOr<RobotModel> m = ModelFromUrdf(text, base_link, tip_link);
  if (!m.ok()) {
    return absl::Status(m.status().code(), absl::StrCat(path, ": ", m.status().message()));
  }
  return m;
}

}  // namespace calib::urdf
