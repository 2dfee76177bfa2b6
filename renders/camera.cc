#include "renders/camera.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <numbers>

#include "models/kinematics.h"
#include "renders/frame_visuals.h"

namespace lb {

Eigen::Matrix4d ViewMatrix(const Camera& camera) {
  const Eigen::Vector3d f = (camera.target - camera.eye).normalized();
  Eigen::Vector3d s = f.cross(camera.up);
  if (s.norm() < 1e-9) s = f.cross(Eigen::Vector3d::UnitY());  // up parallel to the view
  s.normalize();
  const Eigen::Vector3d u = s.cross(f);
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.block<1, 3>(0, 0) = s.transpose();
  m.block<1, 3>(1, 0) = u.transpose();
  m.block<1, 3>(2, 0) = -f.transpose();
  m(0, 3) = -s.dot(camera.eye);
  m(1, 3) = -u.dot(camera.eye);
  m(2, 3) = f.dot(camera.eye);
  return m;
}

Eigen::Matrix4d ProjectionMatrix(const Camera& camera, double aspect) {
  const double t = 1.0 / std::tan(camera.fov_deg * std::numbers::pi / 360.0);
  const double n = camera.near, f = camera.far;
  Eigen::Matrix4d m = Eigen::Matrix4d::Zero();
  m(0, 0) = t / aspect;
  m(1, 1) = t;
  m(2, 2) = (f + n) / (n - f);
  m(2, 3) = 2 * f * n / (n - f);
  m(3, 2) = -1;
  return m;
}

Eigen::Vector4d ProjectToViewport(const Camera& camera, const Viewport& viewport,
                                  const Eigen::Vector3d& world) {
  const Eigen::Vector4d clip =
      ProjectionMatrix(camera, viewport.aspect()) * ViewMatrix(camera) * world.homogeneous();
  const Eigen::Vector3d ndc = clip.head<3>() / clip.w();
  return Eigen::Vector4d(viewport.x + 0.5 * (ndc.x() + 1) * viewport.width,
                         viewport.y + 0.5 * (1 - ndc.y()) * viewport.height, 0.5 * (ndc.z() + 1),
                         clip.w());
}

void VisualCorners(const VisualSpec& v, Eigen::Vector3d corners[8]) {
  Eigen::Vector3d half;
  switch (v.shape) {
    case Shape::kBox:
      half = 0.5 * v.size;
      break;
    case Shape::kCylinder:
      half = Eigen::Vector3d(v.size.x(), v.size.y(), 0.5 * v.size.z());
      break;
    case Shape::kCapsule:
      half = Eigen::Vector3d(v.size.x(), v.size.y(), 0.5 * v.size.z() + v.size.x());
      break;
    case Shape::kSphere:
    default:
      half = Eigen::Vector3d::Constant(v.size.x());
      break;
  }
  for (int i = 0; i < 8; ++i) {
    const Eigen::Vector3d local((i & 1) ? half.x() : -half.x(), (i & 2) ? half.y() : -half.y(),
                                (i & 4) ? half.z() : -half.z());
    corners[i] = v.pose.Apply(local);
  }
}

Eigen::Vector3d SceneUp(const ModelSpec& spec) {
  const double g = spec.gravity.norm();
  if (!(g > 1e-12) || !spec.gravity.allFinite()) return Eigen::Vector3d::UnitZ();
  return -spec.gravity / g;
}

Eigen::Matrix3d WorldToDisplay(const Eigen::Vector3d& up) {
  return Eigen::Quaterniond::FromTwoVectors(up, Eigen::Vector3d::UnitZ()).toRotationMatrix();
}

SceneBounds ComputeSceneBounds(const ModelSpec& spec, const Eigen::Vector3d& up_in) {
  const Eigen::Vector3d up = up_in.norm() > 1e-12 ? up_in.normalized() : SceneUp(spec);
  const int n = spec.num_joints();
  // The range each joint is sampled over.
  std::vector<double> lo(n), hi(n);
  for (int j = 0; j < n; ++j) {
    const JointSpec& joint = spec.joints[j];
    const double span = joint.type == JointType::kRevolute ? std::numbers::pi : 0.1;
    lo[j] = std::isfinite(joint.lower) ? joint.lower : -span;
    hi[j] = std::isfinite(joint.upper) ? joint.upper : span;
  }
  constexpr int kSamples = 9;
  std::vector<Eigen::VectorXd> configs;
  configs.push_back(Eigen::VectorXd::Zero(n));
  for (int s = 0; s < kSamples; ++s) {
    const double a = static_cast<double>(s) / (kSamples - 1);
    Eigen::VectorXd all(n);
    for (int j = 0; j < n; ++j) {
      Eigen::VectorXd one = Eigen::VectorXd::Zero(n);
      one[j] = lo[j] + a * (hi[j] - lo[j]);
      configs.push_back(one);
      all[j] = one[j];
    }
    configs.push_back(all);
  }
  // A fixed linear congruential sequence: the same configurations on every run.
  uint64_t state = 0x9E3779B97F4A7C15ull;
  for (int c = 0; c < 64; ++c) {
    Eigen::VectorXd q(n);
    for (int j = 0; j < n; ++j) {
      state = state * 6364136223846793005ull + 1442695040888963407ull;
      const double u = static_cast<double>(state >> 11) / static_cast<double>(1ull << 53);
      q[j] = lo[j] + u * (hi[j] - lo[j]);
    }
    configs.push_back(q);
  }

  SceneBounds b;
  b.up = up;
  double lowest = std::numeric_limits<double>::infinity();  // along up
  b.min = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  b.max = -b.min;
  std::vector<Pose> poses(spec.bodies.size());
  Eigen::Vector3d corners[8];
  for (const Eigen::VectorXd& q : configs) {
    ForwardKinematicsInto(spec, q, &poses);
    for (const VisualSpec& v : spec.visuals) {
      const Pose body =
          v.body >= 0 && v.body < static_cast<int>(poses.size()) ? poses[v.body] : Pose{};
      VisualCorners(v, corners);
      for (const Eigen::Vector3d& c : corners) {
        const Eigen::Vector3d w = body.Apply(c);
        b.min = b.min.cwiseMin(w);
        b.max = b.max.cwiseMax(w);
        lowest = std::min(lowest, up.dot(w));
        b.points.push_back(w);
      }
    }
    // Links: the boxes around their two ends (radius wide), so a stretched spring is framed.
    for (const LinkVisualSpec& link : spec.links) {
      const auto pose = [&](int body) {
        return body >= 0 && body < static_cast<int>(poses.size()) ? poses[body] : Pose{};
      };
      const Eigen::Vector3d r = Eigen::Vector3d::Constant(link.radius);
      for (const Eigen::Vector3d& end :
           {pose(link.body_a).Apply(link.point_a), pose(link.body_b).Apply(link.point_b)}) {
        b.min = b.min.cwiseMin(end - r);
        b.max = b.max.cwiseMax(end + r);
        lowest = std::min(lowest, up.dot(end) - link.radius);
        b.points.push_back(end);
      }
    }
    if (spec.visuals.empty() && spec.links.empty()) {
      for (const Pose& p : poses) {
        b.min = b.min.cwiseMin(p.position - Eigen::Vector3d::Constant(0.5));
        b.max = b.max.cwiseMax(p.position + Eigen::Vector3d::Constant(0.5));
        lowest = std::min(lowest, up.dot(p.position) - 0.5);
      }
    }
  }
  if (!b.min.allFinite() || !b.max.allFinite()) {
    b.min = Eigen::Vector3d::Constant(-0.5);
    b.max = Eigen::Vector3d::Constant(0.5);
  }
  b.ground_z = std::isfinite(lowest) ? std::min(0.0, lowest) : std::min(0.0, up.dot(b.min));
  if (!spec.roads.empty()) {
    // A road is the ground: the ground plane lies under the road slabs (their contact height
    // less the slab depth), whatever the sampled joint ranges reach. The scene lowers it
    // further by the lowest recorded road value (SceneRenderer).
    b.ground_z = std::numeric_limits<double>::infinity();
    for (const RoadVisualSpec& road : spec.roads) {
      b.ground_z = std::min(b.ground_z, road.contact.z() - RoadSlabDepth(road));
    }
  }
  // The origin (axes) and the ground belong to the picture.
  b.min = b.min.cwiseMin(b.ground_z * up);
  b.max = b.max.cwiseMax(b.ground_z * up);
  return b;
}

Camera FrameBounds(const SceneBounds& bounds, double aspect, double fov_deg, double elevation_deg,
                   double azimuth_deg) {
  const double deg = std::numbers::pi / 180;
  Camera cam;
  cam.fov_deg = fov_deg;
  cam.target = bounds.center();
  cam.up = bounds.up;
  const Eigen::Vector3d dir_display(std::cos(elevation_deg * deg) * std::cos(azimuth_deg * deg),
                                    std::cos(elevation_deg * deg) * std::sin(azimuth_deg * deg),
                                    std::sin(elevation_deg * deg));
  const Eigen::Vector3d dir = WorldToDisplay(bounds.up).transpose() * dir_display;
  const double r = std::max(bounds.radius(), 1e-3);
  std::vector<Eigen::Vector3d> points = bounds.points;
  if (points.empty()) {
    for (int i = 0; i < 8; ++i) {
      points.emplace_back((i & 1) ? bounds.max.x() : bounds.min.x(),
                          (i & 2) ? bounds.max.y() : bounds.min.y(),
                          (i & 4) ? bounds.max.z() : bounds.min.z());
    }
  }
  points.push_back(bounds.ground_z * bounds.up);
  // Bisect the distance at which every point just fits into 92% of the view.
  auto fits = [&](double d) {
    Camera c = cam;
    c.eye = cam.target + d * dir;
    c.near = std::max(1e-4, 0.01 * d);
    c.far = d + 10 * r;
    const Eigen::Matrix4d m = ProjectionMatrix(c, aspect) * ViewMatrix(c);
    for (const Eigen::Vector3d& p : points) {
      const Eigen::Vector4d clip = m * p.homogeneous();
      if (clip.w() <= c.near) return false;
      if (std::abs(clip.x()) > 0.92 * clip.w() || std::abs(clip.y()) > 0.92 * clip.w()) {
        return false;
      }
    }
    return true;
  };
  double lo = 0.05 * r, hi = 0.1 * r;
  while (!fits(hi) && hi < 1e4 * r) hi *= 1.5;
  for (int i = 0; i < 30; ++i) {
    const double mid = 0.5 * (lo + hi);
    (fits(mid) ? hi : lo) = mid;
  }
  cam.eye = cam.target + hi * dir;
  FitClipPlanes(bounds, &cam);
  return cam;
}

void FitClipPlanes(const SceneBounds& bounds, Camera* camera) {
  const double r = std::max(bounds.radius(), 1e-3);
  const double d = (camera->eye - bounds.center()).norm();
  camera->near = std::max(1e-4, std::min(0.02 * d, 0.5 * std::max(d - r, 0.02 * r)));
  camera->far = d + 12 * r;
}

Camera DefaultCamera(const ModelSpec& spec, double aspect) {
  return FrameBounds(ComputeSceneBounds(spec), aspect);
}

}  // namespace lb
