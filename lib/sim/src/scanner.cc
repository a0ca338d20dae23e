// The synthetic scanner: sampling, occlusion, noise, clutter. See scanner.h.
//
// Random streams: every component of the scene (face j of jig k, the flange disc of jig k,
// the holes of jig k, the outliers of jig k, the background wall) draws from its own
// std::mt19937_64 seeded from (options.seed, jig index, component), and every sampled
// point consumes the same number of draws whether or not it is kept. So switching clutter
// on or off never changes the face points that stay visible, which tests rely on.
#include "calib/sim/scanner.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "calib/cloud/huge_pages.h"

namespace calib::sim {
namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;

constexpr std::size_t kMaxRenderedPoints = 50'000'000;
// A ray that reaches a primitive before this fraction of its length is occluded; the
// margin keeps a surface point from occluding itself (0.7 um at 700 mm).
constexpr double kOcclusionTMax = 1.0 - 1e-9;

std::uint64_t SplitMix64(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

enum Stream : std::uint64_t {
  kStreamFace0 = 0,
  kStreamFlange = 3,
  kStreamHoles = 4,
  kStreamOutliers = 5,
  kStreamWall = 6,
};

std::uint64_t SubSeed(std::uint64_t seed, std::uint64_t jig, std::uint64_t stream) {
  return SplitMix64(SplitMix64(seed) ^ SplitMix64((jig << 8) | stream));
}

// Uniform doubles in [0, 1) from the top 53 bits, and standard normals (portable across
// standard libraries, unlike std::*_distribution).
class Rng {
 public:
  explicit Rng(std::uint64_t seed) : engine_(seed) {}
  double Uniform() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }
  // Two uniforms in [0, 1) with 32-bit resolution from one draw (2^-32 of a 50 mm leg is
  // 1e-8 mm): half the generator cost for positions.
  void Uniform2(double* a, double* b) {
    const std::uint64_t r = engine_();
    *a = static_cast<double>(r >> 32) * 0x1.0p-32;
    *b = static_cast<double>(r & 0xFFFFFFFFull) * 0x1.0p-32;
  }
  // Marsaglia's polar method: no trigonometry, one log and one sqrt per pair.
  double Normal() {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    double x, y, r2;
    do {
      Uniform2(&x, &y);
      x = 2.0 * x - 1.0;
      y = 2.0 * y - 1.0;
      r2 = x * x + y * y;
    } while (r2 >= 1.0 || r2 == 0.0);
    const double f = std::sqrt(-2.0 * std::log(r2) / r2);
    spare_ = y * f;
    has_spare_ = true;
    return x * f;
  }

 private:
  std::mt19937_64 engine_;
  double spare_ = 0.0;
  bool has_spare_ = false;
};

// One jig placed in the scanner frame, with what occlusion tests need.
struct PlacedJig {
  Vector3d apex;
  Matrix3d rotation;
  Matrix3d rotation_t;                     // rotation^T: scanner -> jig frame
  Vector3d origin_jig = Vector3d::Zero();  // the scanner origin in the jig frame
  double leg = 0.0;
  // Flange disc (when enabled): centre, unit normal towards the apex side, radius.
  bool has_flange = false;
  Vector3d flange_centre = Vector3d::Zero();
  Vector3d flange_normal = Vector3d::Zero();
  Vector3d flange_u = Vector3d::Zero();
  Vector3d flange_v = Vector3d::Zero();
  double flange_radius = 0.0;
  // Bounding sphere of the tetrahedron, for a quick reject.
  Vector3d sphere_centre = Vector3d::Zero();
  double sphere_radius2 = 0.0;
};

// Does the segment from the origin to p (t in [0, kOcclusionTMax]) meet the solid
// tetrahedron {x, y, z >= 0, x + y + z <= L} of the jig?
bool SegmentHitsTetra(const PlacedJig& jig, const Vector3d& p) {
  // Quick reject: distance from the sphere centre to the segment.
  const double pp = p.squaredNorm();
  double t_closest = pp > 0 ? jig.sphere_centre.dot(p) / pp : 0.0;
  t_closest = std::clamp(t_closest, 0.0, 1.0);
  if ((t_closest * p - jig.sphere_centre).squaredNorm() > jig.sphere_radius2) return false;

  const Vector3d& o = jig.origin_jig;
  const Vector3d d = jig.rotation_t * p;
  double t0 = 0.0;
  double t1 = kOcclusionTMax;
  // Half-space a . x <= c  <=>  a.o + t a.d <= c.
  auto clip = [&](double ao, double ad, double c) {
    if (std::abs(ad) < 1e-300) return ao <= c;
    const double t = (c - ao) / ad;
    if (ad > 0) {
      t1 = std::min(t1, t);
    } else {
      t0 = std::max(t0, t);
    }
    return t0 < t1;
  };
  return clip(-o.x(), -d.x(), 0.0) && clip(-o.y(), -d.y(), 0.0) && clip(-o.z(), -d.z(), 0.0) &&
         clip(o.sum(), d.sum(), jig.leg) && t0 < t1;
}

bool SegmentHitsDisc(const PlacedJig& jig, const Vector3d& p) {
  const double np = jig.flange_normal.dot(p);
  if (std::abs(np) < 1e-300) return false;
  const double t = jig.flange_normal.dot(jig.flange_centre) / np;
  if (!(t > 0.0 && t < kOcclusionTMax)) return false;
  return (t * p - jig.flange_centre).squaredNorm() <= jig.flange_radius * jig.flange_radius;
}

struct Wall {
  bool enabled = false;
  double z = 0.0;
  double half = 0.0;
};

bool SegmentHitsWall(const Wall& wall, const Vector3d& p) {
  if (!wall.enabled || p.z() <= 0.0) return false;
  const double t = wall.z / p.z();
  if (!(t > 0.0 && t < kOcclusionTMax)) return false;
  return std::abs(t * p.x()) <= wall.half && std::abs(t * p.y()) <= wall.half;
}

// What a surface point belongs to, so that it is not tested against itself.
struct Owner {
  int jig = -1;  // -1: the wall
  bool is_flange = false;
};

// Is the surface point p hidden from the scanner by any other primitive? A face point is
// never hidden by its own tetrahedron (a front-facing face of a convex solid is where the
// viewing ray enters it), nor a flange point by its own disc.
bool Occluded(const std::vector<PlacedJig>& jigs, const Wall& wall, const Owner& owner,
              const Vector3d& p) {
  for (int k = 0; k < static_cast<int>(jigs.size()); ++k) {
    const PlacedJig& jig = jigs[k];
    const bool own = k == owner.jig;
    if (!(own && !owner.is_flange) && SegmentHitsTetra(jig, p)) return true;
    if (jig.has_flange && !(own && owner.is_flange) && SegmentHitsDisc(jig, p)) return true;
  }
  if (owner.jig >= 0 && SegmentHitsWall(wall, p)) return true;
  return false;
}

struct Hole {
  int face = 0;
  Vector3d centre;  // scanner frame, on the face
};

void Emit(const Vector3d& p, double sigma, double g, std::int8_t label, RenderedScan& out) {
  const Vector3d q = p + (sigma * g / p.norm()) * p;
  out.cloud.points.emplace_back(q.cast<float>());
  out.labels.push_back(label);
}

std::size_t CountFor(double density, double area) {
  return static_cast<std::size_t>(std::llround(density * area));
}

}  // namespace

absl::Status ScanOptions::Validate() const {
  auto bad = [](const char* field, double value, const char* range) {
    return absl::InvalidArgumentError(
        absl::StrFormat("ScanOptions.%s = %g is out of range: must be %s", field, value, range));
  };
  if (target_points == 0 && !(std::isfinite(density_pts_per_mm2) && density_pts_per_mm2 > 0 &&
                              density_pts_per_mm2 <= 10'000)) {
    return bad("density_pts_per_mm2", density_pts_per_mm2,
               "in (0, 10000] points/mm^2 (or set target_points)");
  }
  if (target_points > kMaxRenderedPoints) {
    return bad("target_points", static_cast<double>(target_points), "at most 50000000");
  }
  if (!(std::isfinite(noise_sigma_mm) && noise_sigma_mm >= 0 && noise_sigma_mm <= 100)) {
    return bad("noise_sigma_mm", noise_sigma_mm, "in [0, 100] mm");
  }
  if (!(std::isfinite(outlier_fraction) && outlier_fraction >= 0 && outlier_fraction <= 10)) {
    return bad("outlier_fraction", outlier_fraction, "in [0, 10]");
  }
  if (!(std::isfinite(flange_radius_mm) && flange_radius_mm > 0 && flange_radius_mm <= 10'000)) {
    return bad("flange_radius_mm", flange_radius_mm, "in (0, 10000] mm");
  }
  if (!(std::isfinite(flange_offset_mm) && flange_offset_mm >= 0 && flange_offset_mm <= 10'000)) {
    return bad("flange_offset_mm", flange_offset_mm, "in [0, 10000] mm");
  }
  if (!(std::isfinite(background_z_mm) && background_z_mm > 0 && background_z_mm <= 100'000)) {
    return bad("background_z_mm", background_z_mm, "in (0, 100000] mm");
  }
  if (!(std::isfinite(background_half_size_mm) && background_half_size_mm > 0 &&
        background_half_size_mm <= 10'000)) {
    return bad("background_half_size_mm", background_half_size_mm, "in (0, 10000] mm");
  }
  if (holes < 0 || holes > 10'000) {
    return bad("holes", holes, "in [0, 10000]");
  }
  if (!(std::isfinite(hole_radius_mm) && hole_radius_mm >= 0 && hole_radius_mm <= 10'000)) {
    return bad("hole_radius_mm", hole_radius_mm, "in [0, 10000] mm");
  }
  if (hidden_faces_mask > 7u) {
    return bad("hidden_faces_mask", hidden_faces_mask, "a 3-bit mask (0..7)");
  }
  return absl::OkStatus();
}

double EffectiveDensityPtsPerMm2(const feature::CubeCornerJig& jig, const ScanOptions& options) {
  if (options.target_points > 0) {
    const double faces_area = 1.5 * jig.leg_length_mm * jig.leg_length_mm;
    return static_cast<double>(options.target_points) / faces_area;
  }
  return options.density_pts_per_mm2;
}

absl::StatusOr<RenderedScan> RenderScan(const feature::CubeCornerJig& jig,
                                        const std::vector<feature::JigPose>& poses,
                                        const ScanOptions& options) {
  if (absl::Status s = jig.Validate(); !s.ok()) return s;
  if (absl::Status s = options.Validate(); !s.ok()) return s;
  if (poses.empty()) {
    return absl::InvalidArgumentError("RenderScan: no jig poses given; pass at least one");
  }
  for (std::size_t k = 0; k < poses.size(); ++k) {
    const feature::JigPose& pose = poses[k];
    if (!pose.apex_mm.allFinite() || !pose.rotation.allFinite()) {
      return absl::InvalidArgumentError(
          absl::StrCat("RenderScan: pose ", k, " has non-finite apex_mm or rotation"));
    }
    const double orth =
        (pose.rotation.transpose() * pose.rotation - Matrix3d::Identity()).cwiseAbs().maxCoeff();
    if (orth > 1e-6 || pose.rotation.determinant() < 0) {
      return absl::InvalidArgumentError(absl::StrFormat(
          "RenderScan: pose %d rotation is not a proper rotation (|R^T R - I| = %.3g, det = "
          "%.6f); orthonormalise it",
          k, orth, pose.rotation.determinant()));
    }
  }

  const double leg = jig.leg_length_mm;
  const double density = EffectiveDensityPtsPerMm2(jig, options);
  const double face_area = 0.5 * leg * leg;
  const double disc_area = std::numbers::pi * options.flange_radius_mm * options.flange_radius_mm;
  const double wall_area = 4.0 * options.background_half_size_mm * options.background_half_size_mm;
  const double per_jig_area = 3 * face_area + (options.flange_plate ? disc_area : 0.0);
  const double expected = density * (static_cast<double>(poses.size()) * per_jig_area *
                                         (1.0 + options.outlier_fraction) +
                                     (options.background_wall ? wall_area : 0.0));
  if (!(expected <= static_cast<double>(kMaxRenderedPoints))) {
    return absl::InvalidArgumentError(
        absl::StrFormat("RenderScan: the scene would sample %.3g points, more than %d; lower "
                        "density_pts_per_mm2 / target_points or the clutter sizes",
                        expected, kMaxRenderedPoints));
  }

  const Vector3d axis_jig = Vector3d::Ones().normalized();
  std::vector<PlacedJig> placed(poses.size());
  for (std::size_t k = 0; k < poses.size(); ++k) {
    PlacedJig& pj = placed[k];
    pj.apex = poses[k].apex_mm;
    pj.rotation = poses[k].rotation;
    pj.rotation_t = pj.rotation.transpose();
    pj.origin_jig = pj.rotation_t * (-pj.apex);
    pj.leg = leg;
    pj.sphere_centre = pj.apex + pj.rotation * (Vector3d::Constant(leg / 4.0));
    // Farthest vertex from the centroid (L/4,L/4,L/4): a leg vertex, |(3L/4, -L/4, -L/4)|.
    const double r = leg * std::sqrt(11.0) / 4.0 * (1.0 + 1e-9) + 1e-9;
    pj.sphere_radius2 = r * r;
    if (options.flange_plate) {
      pj.has_flange = true;
      const Vector3d axis = pj.rotation * axis_jig;  // apex -> base
      pj.flange_centre = pj.apex + (leg / std::sqrt(3.0) + options.flange_offset_mm) * axis;
      pj.flange_normal = -axis;  // towards the apex side
      pj.flange_u = pj.rotation * Vector3d(1, -1, 0).normalized();
      pj.flange_v = axis.cross(pj.flange_u);
      pj.flange_radius = options.flange_radius_mm;
    }
  }
  Wall wall;
  wall.enabled = options.background_wall;
  wall.z = options.background_z_mm;
  wall.half = options.background_half_size_mm;

  RenderedScan out;
  out.cloud.points.reserve(static_cast<std::size_t>(expected * 1.01) + 16);
  out.labels.reserve(static_cast<std::size_t>(expected * 1.01) + 16);
  cloud::AdviseHugePages(out.cloud.points.data(),
                         out.cloud.points.capacity() * sizeof(Eigen::Vector3f));
  cloud::AdviseHugePages(out.labels.data(), out.labels.capacity());
  const double sigma = options.noise_sigma_mm;

  for (std::size_t k = 0; k < poses.size(); ++k) {
    const PlacedJig& pj = placed[k];
    const Owner face_owner{static_cast<int>(k), false};
    const std::size_t jig_begin = out.cloud.points.size();

    // Holes: discs on the faces, centres uniform over the three triangles.
    std::vector<Hole> holes;
    {
      Rng rng(SubSeed(options.seed, k, kStreamHoles));
      for (int h = 0; h < options.holes; ++h) {
        const int face = std::min(2, static_cast<int>(rng.Uniform() * 3.0));
        double u = rng.Uniform();
        double v = rng.Uniform();
        if (u + v > 1.0) {
          u = 1.0 - u;
          v = 1.0 - v;
        }
        const Vector3d c = pj.apex + leg * (u * pj.rotation.col((face + 1) % 3) +
                                            v * pj.rotation.col((face + 2) % 3));
        holes.push_back({face, c});
      }
    }
    const double hole_r2 = options.hole_radius_mm * options.hole_radius_mm;

    // The three faces.
    const std::size_t n_face = CountFor(density, face_area);
    for (int j = 0; j < 3; ++j) {
      if (options.hidden_faces_mask & (1u << j)) continue;
      const Vector3d normal = -pj.rotation.col(j);
      if (!(normal.dot(pj.apex) < 0.0)) continue;  // back-facing
      const Vector3d e1 = leg * pj.rotation.col((j + 1) % 3);
      const Vector3d e2 = leg * pj.rotation.col((j + 2) % 3);
      std::vector<const Hole*> face_holes;
      for (const Hole& h : holes) {
        if (h.face == j) face_holes.push_back(&h);
      }
      Rng rng(SubSeed(options.seed, k, kStreamFace0 + j));
      for (std::size_t i = 0; i < n_face; ++i) {
        double u, v;
        rng.Uniform2(&u, &v);
        const double g = rng.Normal();
        if (u + v > 1.0) {
          u = 1.0 - u;
          v = 1.0 - v;
        }
        const Vector3d p = pj.apex + u * e1 + v * e2;
        bool in_hole = false;
        for (const Hole* h : face_holes) {
          if ((p - h->centre).squaredNorm() < hole_r2) {
            in_hole = true;
            break;
          }
        }
        if (in_hole || p.z() <= 0.0 || Occluded(placed, wall, face_owner, p)) continue;
        Emit(p, sigma, g, static_cast<std::int8_t>(kLabelFace0 + j), out);
      }
    }

    // The flange disc.
    if (pj.has_flange && pj.flange_normal.dot(pj.flange_centre) < 0.0) {
      const Owner owner{static_cast<int>(k), true};
      const std::size_t n = CountFor(density, disc_area);
      Rng rng(SubSeed(options.seed, k, kStreamFlange));
      for (std::size_t i = 0; i < n; ++i) {
        double a, b;  // uniform in the unit disc, by rejection from the square
        do {
          rng.Uniform2(&a, &b);
          a = 2.0 * a - 1.0;
          b = 2.0 * b - 1.0;
        } while (a * a + b * b > 1.0);
        const double g = rng.Normal();
        const Vector3d p =
            pj.flange_centre + pj.flange_radius * (a * pj.flange_u + b * pj.flange_v);
        if (p.z() <= 0.0 || Occluded(placed, wall, owner, p)) continue;
        Emit(p, sigma, g, kLabelFlange, out);
      }
    }

    // Outliers, uniform in the jig's bounding box inflated by 10 % of the leg.
    if (options.outlier_fraction > 0.0) {
      const std::size_t surface = out.cloud.points.size() - jig_begin;
      const std::size_t n = static_cast<std::size_t>(
          std::llround(options.outlier_fraction * static_cast<double>(surface)));
      Vector3d lo = pj.apex;
      Vector3d hi = pj.apex;
      for (int a = 0; a < 3; ++a) {
        const Vector3d vtx = pj.apex + leg * pj.rotation.col(a);
        lo = lo.cwiseMin(vtx);
        hi = hi.cwiseMax(vtx);
      }
      lo.array() -= 0.1 * leg;
      hi.array() += 0.1 * leg;
      Rng rng(SubSeed(options.seed, k, kStreamOutliers));
      for (std::size_t i = 0; i < n; ++i) {
        const Vector3d p(lo.x() + (hi.x() - lo.x()) * rng.Uniform(),
                         lo.y() + (hi.y() - lo.y()) * rng.Uniform(),
                         lo.z() + (hi.z() - lo.z()) * rng.Uniform());
        out.cloud.points.emplace_back(p.cast<float>());
        out.labels.push_back(kLabelOutlier);
      }
    }
  }

  // The background wall z = background_z_mm, |x|, |y| <= half size; its normal -z faces the
  // scanner.
  if (wall.enabled) {
    const Owner owner{-1, false};
    const std::size_t n = CountFor(density, wall_area);
    Rng rng(SubSeed(options.seed, poses.size(), kStreamWall));
    for (std::size_t i = 0; i < n; ++i) {
      double x, y;
      rng.Uniform2(&x, &y);
      x = wall.half * (2.0 * x - 1.0);
      y = wall.half * (2.0 * y - 1.0);
      const double g = rng.Normal();
      const Vector3d p(x, y, wall.z);
      if (Occluded(placed, wall, owner, p)) continue;
      Emit(p, sigma, g, kLabelBackground, out);
    }
  }
  return out;
}

feature::JigPose FacingPose(const Eigen::Vector3d& apex_mm, double tilt_deg, double spin_deg,
                            std::uint64_t seed) {
  constexpr double kDeg = std::numbers::pi / 180.0;
  const Vector3d axis_jig = Vector3d::Ones().normalized();
  Vector3d view =
      apex_mm.allFinite() && apex_mm.norm() > 1e-12 ? apex_mm.normalized() : Vector3d::UnitZ();
  // Base rotation: the symmetry axis onto the viewing direction.
  const Matrix3d base = Eigen::Quaterniond::FromTwoVectors(axis_jig, view).toRotationMatrix();
  const Matrix3d spin =
      Eigen::AngleAxisd(std::isfinite(spin_deg) ? spin_deg * kDeg : 0.0, view).toRotationMatrix();
  // Tilt about a random axis perpendicular to the viewing direction.
  Rng rng(SplitMix64(seed ^ 0x5A17C0DEull));
  const double psi = 2.0 * std::numbers::pi * rng.Uniform();
  Vector3d p1 = view.unitOrthogonal();
  Vector3d p2 = view.cross(p1);
  const Vector3d tilt_axis = std::cos(psi) * p1 + std::sin(psi) * p2;
  const Matrix3d tilt =
      Eigen::AngleAxisd(std::isfinite(tilt_deg) ? tilt_deg * kDeg : 0.0, tilt_axis)
          .toRotationMatrix();
  feature::JigPose pose;
  pose.apex_mm = apex_mm;
  pose.rotation = tilt * spin * base;
  return pose;
}

}  // namespace calib::sim
