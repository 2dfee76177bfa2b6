#pragma once
/// Pinhole camera, viewports and the default camera that frames a model.
///
/// Conventions: the world frame is the spec's (right-handed, metres; up in the scene is
/// -gravity, SceneUp). Pixel coordinates are x to the right and y down from the top-left
/// corner of the frame, with pixel (i, j) covering [i, i+1) x [j, j+1), so its centre is (i+0.5, j+0.5).

#include <Eigen/Core>
#include <vector>

#include "models/model_spec.h"

namespace lb {

/// A rectangle of a frame in pixels (x right, y down from the frame's top-left corner).
struct Viewport {
  int x = 0, y = 0, width = 0, height = 0;
  double aspect() const { return height > 0 ? static_cast<double>(width) / height : 1.0; }
};

/// A perspective camera in the world frame.
struct Camera {
  Eigen::Vector3d eye = Eigen::Vector3d(2, -2, 1.5);  ///< m, world.
  Eigen::Vector3d target = Eigen::Vector3d::Zero();   ///< m, world: the point looked at.
  Eigen::Vector3d up = Eigen::Vector3d::UnitZ();      ///< World direction that is up on screen.
  double fov_deg = 40;                                ///< Vertical field of view (degrees).
  double near = 0.01;                                 ///< m, near clipping distance.
  double far = 100;                                   ///< m, far clipping distance.
};

/// World -> camera (OpenGL eye space: x right, y up, looking along -z).
Eigen::Matrix4d ViewMatrix(const Camera& camera);
/// Camera -> clip space (OpenGL, depth in [-1, 1]) for a viewport of the given aspect (w/h).
Eigen::Matrix4d ProjectionMatrix(const Camera& camera, double aspect);

/// Projects a world point into `viewport`: (x, y) in frame pixels (see the file comment),
/// z = window depth in [0, 1] (outside if the point is clipped), and w <= 0 if the point is
/// behind the camera (then x, y are meaningless). Returns (x, y, z, w_clip).
Eigen::Vector4d ProjectToViewport(const Camera& camera, const Viewport& viewport,
                                  const Eigen::Vector3d& world);

/// Axis-aligned extents of a model's visuals (world frame, m) over the joint configurations
/// the model can reach, plus the ground height under it.
struct SceneBounds {
  /// World direction that is up in the scene (unit): the ground is normal to it, the camera
  /// looks down along it. SceneUp(spec) by default.
  Eigen::Vector3d up = Eigen::Vector3d::UnitZ();
  Eigen::Vector3d min = Eigen::Vector3d::Constant(-0.5);
  Eigen::Vector3d max = Eigen::Vector3d::Constant(0.5);
  /// m, height along `up`: min(0, lowest visual point along up), or with road visuals the
  /// lowest road contact height less its slab depth (RoadSlabDepth); the ground is drawn here.
  double ground_z = 0;
  /// World points the visuals' boxes reach (corners over the sampled configurations): the
  /// default camera fits these, which frames a round workspace tighter than the box does.
  std::vector<Eigen::Vector3d> points;
  Eigen::Vector3d center() const { return 0.5 * (min + max); }
  double radius() const { return 0.5 * (max - min).norm(); }
};

/// Bounds of every visual (their local boxes moved by the bodies) and every link's two ends
/// (a box of its radius around each) over a deterministic set
/// of configurations: all joints at 0, each joint alone across its range, all joints together
/// across their ranges, and 64 fixed pseudo-random configurations. A joint's range is its
/// limits, else [-pi, pi] (revolute) or [-0.1, 0.1] m (prismatic). A spec without visuals
/// and links gives a 1 m box around the body origins. Road ribbons only set the ground height
/// (they run out of the picture as a road does; the camera frames the bodies).
/// `up` (unit, world) sets the ground height; zero = SceneUp(spec).
SceneBounds ComputeSceneBounds(const ModelSpec& spec,
                               const Eigen::Vector3d& up = Eigen::Vector3d::Zero());

/// The scene's up direction of a model: -gravity normalised, +z when its gravity is zero.
Eigen::Vector3d SceneUp(const ModelSpec& spec);

/// The rotation from world to the scene's display frame, in which `up` (unit) is +z: the
/// shortest rotation taking `up` onto +z (identity for up = +z). Ground, grid, lights,
/// shadows and the default camera's azimuth and elevation are defined in that frame.
Eigen::Matrix3d WorldToDisplay(const Eigen::Vector3d& up);

/// The eight corners of the local bounding box of a visual, in its body frame.
void VisualCorners(const VisualSpec& visual, Eigen::Vector3d corners[8]);

/// A camera that frames `bounds` in a viewport of the given aspect: looking at the centre of
/// the bounds from `azimuth_deg` (about bounds.up, from the display frame's +x, see
/// WorldToDisplay) and `elevation_deg` above the horizon (the plane normal to bounds.up),
/// with bounds.up up on screen,
/// as close as keeps every point of `bounds.points` (else the box corners) and the origin
/// inside 92% of the view.
Camera FrameBounds(const SceneBounds& bounds, double aspect, double fov_deg = 35,
                   double elevation_deg = 35, double azimuth_deg = -55);

/// Sets `camera->near` and `far` so that the bounds and the ground around them (out to 12
/// radii) lie between them with ample depth resolution.
void FitClipPlanes(const SceneBounds& bounds, Camera* camera);

/// The model's default camera: FrameBounds(ComputeSceneBounds(spec), aspect) — looking down
/// at 35 degrees from the front right (azimuth -55 degrees), 35 degree vertical field of view,
/// up = SceneUp(spec) (a y-up model with gravity -y is seen with +y up, from +z and +x).
Camera DefaultCamera(const ModelSpec& spec, double aspect = 16.0 / 9.0);

}  // namespace lb
