#pragma once
/// The 3-D scene of a model: shaded bodies from the spec's visuals, links (springs, dampers,
/// rods) stretched between bodies and road ribbons rebuilt every frame, a ground plane with a
/// grid that fades into the background, planar shadows and axes at the world origin.
/// Sees only the ModelSpec, body poses and the recorded road displacements (never a Plant or
/// an engine).
///
/// Speed (llvmpipe is a software rasteriser): everything that does not move (background,
/// ground and grid, world-fixed visuals, axes, their shadows) is drawn once per camera and
/// viewport size into a cached layer. Each frame copies that layer, draws the moving shadows
/// into it and the moving bodies multisampled inside the screen rectangle they cover; only
/// that rectangle is resolved (a full-frame 4x resolve alone costs ~11 ms at 1280x720).
/// Links and roads are moving items whose world-frame meshes are rebuilt on the CPU each frame
/// (renders/frame_visuals.h) into one vertex buffer sized once (no GL allocation per frame).

#include <Eigen/Core>
#include <memory>
#include <vector>

#include "models/model_spec.h"
#include "renders/camera.h"
#include "renders/frame_visuals.h"
#include "renders/gl_context.h"
#include "renders/image.h"

namespace lb {

/// A translucent square in the scene (a virtual wall): centred at `point`, normal to `normal`
/// (unit), `size` m on a side; drawn after the opaque geometry, blended, without depth writes,
/// from both sides, with an opaque outline of 1.5% of its size in a darker shade.
struct ScenePlane {
  Eigen::Vector3d point = Eigen::Vector3d::Zero();   ///< m, world.
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();  ///< Unit, world.
  double size = 0;                                    ///< m; 0 = the scene radius.
  Eigen::Vector4d rgba = Eigen::Vector4d(0.30, 0.55, 0.95, 0.28);  ///< 0..1, alpha < 1.
};

/// Width of a ScenePlane's outline (m) for a square of side `size` (m): 1.5% of it.
inline double PlaneOutlineWidth(double size) { return 0.015 * size; }

/// A world polyline (a point's path) drawn as a screen-facing ribbon `width_px` pixels wide,
/// flat colour, depth-tested against the bodies.
struct ScenePolyline {
  std::vector<Eigen::Vector3d> points;  ///< m, world, in drawing order.
  Eigen::Vector4d rgba = Eigen::Vector4d(0.85, 0.20, 0.45, 1.0);
  double width_px = 2.5;
};

/// How the scene looks. Defaults: a light studio look (see renders/README.md).
struct SceneStyle {
  Eigen::Vector3d background = Eigen::Vector3d(0.955, 0.960, 0.968);  ///< Linear RGB 0..1.
  bool ground = true;      ///< The ground plane under the model (at SceneBounds::ground_z).
  bool grid = true;        ///< Grid lines on the ground (minor and major, metres).
  bool axes = true;        ///< x (red), y (green), z (blue) axes at the world origin (never
                           ///< with a road ribbon: they would stand inside its slab).
  bool shadows = true;     ///< Planar shadows of the bodies on the ground (key light).
  bool lighting = true;    ///< false: flat, unlit colours (exact spec colours, for tests).
  double axis_length = 0;  ///< m; 0 = 25% of the scene radius.
  /// World up (ground normal, camera up); zero = SceneUp(spec): -gravity, +z without gravity.
  Eigen::Vector3d up = Eigen::Vector3d::Zero();
  std::vector<ScenePlane> planes;  ///< Translucent squares (virtual walls).
};

class SceneRenderer {
 public:
  /// Builds the meshes and GL programs; needs a current GL context for its whole life.
  /// `width` x `height` is the frame Render() draws; `samples` the MSAA sample count
  /// (0 or 1: none; more than the GL allows is reduced to its maximum, see samples()).
  /// The camera starts as DefaultCamera(spec, width / height), the ground lowered under the
  /// lowest recorded road value. `roads[i]` is what spec.roads[i] shows (RecordedRoadProfile);
  /// a road without one is flat. Throws RenderError if a GL resource cannot be built.
  SceneRenderer(const ModelSpec& spec, int width, int height, int samples = 4,
                SceneStyle style = {}, std::vector<RoadProfile> roads = {});
  ~SceneRenderer();
  SceneRenderer(const SceneRenderer&) = delete;
  SceneRenderer& operator=(const SceneRenderer&) = delete;

  /// Changes the camera (the cached static layer is redrawn on the next frame).
  void SetCamera(const Camera& camera);
  const Camera& camera() const { return camera_; }
  const SceneBounds& bounds() const { return bounds_; }
  const SceneStyle& style() const { return style_; }
  /// Length of the drawn world axes (m), 0 without axes.
  double axis_length() const { return style_.axes ? axis_length_ : 0; }
  int width() const { return width_; }
  int height() const { return height_; }
  /// MSAA samples in use on the moving bodies (0: none).
  int samples() const { return samples_; }

  /// Renders the scene alone, full frame, into `out` (resized to width x height).
  /// `body_poses` has one world pose per spec body (as lb::ForwardKinematics gives them);
  /// `t` (s) is the simulated time the road ribbons show.
  void Render(const std::vector<Pose>& body_poses, Image* out, double t = 0);

  /// Draws the scene into `viewport` of `target` (a single-sampled RenderTarget), replacing
  /// what was there. Used to compose frames (trace panel, side-by-side parity). Leaves
  /// `target` bound. `t` (s): the simulated time the road ribbons show.
  void Draw(const std::vector<Pose>& body_poses, RenderTarget* target, const Viewport& viewport,
            double t = 0);

  /// The world-frame mesh of the links and roads for these poses at time t, as Draw() uploads
  /// it: spec.links in order, then spec.roads (AppendLinkMesh, AppendRoadMesh down to
  /// bounds().ground_z). For tests and tools; no GL.
  Mesh FrameMesh(const std::vector<Pose>& body_poses, double t) const;

  /// Pixel position (x right, y down, pixel centres at i + 0.5) of a world point in the full
  /// frame Render() draws; ProjectToViewport() has the depth and the behind-camera flag.
  Eigen::Vector2d ProjectPoint(const Eigen::Vector3d& world) const;
  /// Same inside `viewport` of a composed frame.
  Eigen::Vector2d ProjectPoint(const Eigen::Vector3d& world, const Viewport& viewport) const;

  /// The polylines the next Draw()/Render() draws (point traces); the caller fills them per
  /// frame. Their vertices, and the planes', are rebuilt each frame.
  std::vector<ScenePolyline>& polylines() { return polylines_; }
  /// The world mesh of the polylines (ribbons for the full frame Render() draws), the planes'
  /// outlines and their fills, as the next Draw() builds it; `translucent_first` receives the
  /// index where the translucent fills begin. For tests and tools; no GL.
  Mesh OverlayMesh(int viewport_height, int* translucent_first = nullptr) const;

  /// World point where the label of world axis a (0 x, 1 y, 2 z) is drawn.
  Eigen::Vector3d AxisTip(int a) const;
  /// The scene's up direction (unit, world).
  const Eigen::Vector3d& up() const { return bounds_.up; }

  /// True if a world-fixed visual (a box around it) hides `world` from the camera (labels
  /// of the axes are skipped then).
  bool HiddenByFixedVisuals(const Eigen::Vector3d& world) const;

 private:
  struct Item {
    int body = -1;             // -1: world-fixed
    int first = 0, count = 0;  // index range in the shared index buffer
    Eigen::Vector4d rgba;
    bool casts_shadow = true;
    Eigen::Vector3d corners[8];  // local box in the body frame (dirty rectangles)
  };
  struct Layer;
  bool moving(const Item& item) const;
  void EnsureLayer(int width, int height);
  void DrawStill(RenderTarget* target);
  void SetFrameUniforms();
  void DrawItems(const std::vector<Pose>& poses, const Eigen::Matrix4d& view_proj, bool shadow_pass,
                 bool moving_items);
  // Links and roads: the frame's mesh (ranges per link, then per road) built on the CPU.
  struct FrameItem {
    int first = 0, count = 0;  // index range in the frame mesh
    Eigen::Vector4d rgba;
    bool road = false;         // no shadow, fades into the background like the ground
  };
  bool has_frame_items() const { return !spec_.links.empty() || !spec_.roads.empty(); }
  void BuildFrameMesh(const std::vector<Pose>& poses, double t, Mesh* mesh,
                      std::vector<FrameItem>* items) const;
  // Rebuilds and uploads the frame mesh and its bounding box.
  void UpdateFrameItems(const std::vector<Pose>& poses, double t);
  void DrawFrameItems(bool shadow_pass);
  // Polylines, plane outlines (opaque) and plane fills (translucent) for a viewport height.
  void BuildOverlayMesh(int viewport_height, Mesh* mesh, std::vector<FrameItem>* items,
                        int* translucent_first) const;
  void UpdateOverlay(int viewport_height);
  void DrawOverlay();
  bool has_overlay() const { return !style_.planes.empty() || !polylines_.empty(); }
  // Screen rectangle (viewport pixels) of the moving bodies.
  PixelRect DirtyRect(const std::vector<Pose>& poses, int width, int height) const;
  // Moving shadows and/or bodies into the bound target (viewport and scissor set).
  void DrawMoving(const std::vector<Pose>& poses, double aspect, bool shadows, bool bodies);
  /// The planar-shadow pass of the still (moving = false) or moving items.
  void DrawShadows(const std::vector<Pose>& poses, const Eigen::Matrix4d& view_proj, bool moving);
  bool casts_shadows() const {
    return style_.ground && style_.shadows && key_light_.dot(bounds_.up) > 0.05;
  }

  ModelSpec spec_;
  SceneStyle style_;
  SceneBounds bounds_;
  Camera camera_;
  int width_, height_, samples_;
  std::vector<Item> items_;
  unsigned vao_ = 0, vbo_ = 0, ibo_ = 0;
  unsigned ground_vao_ = 0, ground_vbo_ = 0;
  std::vector<RoadProfile> roads_;      // one per spec road
  unsigned frame_vao_ = 0, frame_vbo_ = 0, frame_ibo_ = 0;
  size_t frame_vbo_bytes_ = 0, frame_ibo_bytes_ = 0;
  Mesh frame_mesh_;                     // scratch, capacity kept between frames
  std::vector<FrameItem> frame_items_;
  Eigen::Vector3d frame_min_, frame_max_;  // world box of the frame mesh (dirty rectangles)
  bool frame_mesh_empty_ = true;
  struct Programs;
  std::unique_ptr<Programs> programs_;
  std::unique_ptr<RenderTarget> target_;  // Render()'s own frame
  std::unique_ptr<Layer> layer_;          // cached static layer for one viewport size
  Eigen::Matrix4d shadow_matrix_ = Eigen::Matrix4d::Identity();
  Eigen::Vector3d key_light_, fill_light_;
  double minor_ = 0.1, major_ = 0.5;  // grid spacing (m)
  double axis_length_ = 0;
  Eigen::Matrix3d to_display_ = Eigen::Matrix3d::Identity();  // WorldToDisplay(up)
  std::vector<ScenePolyline> polylines_;
  unsigned overlay_vao_ = 0, overlay_vbo_ = 0, overlay_ibo_ = 0;
  size_t overlay_vbo_bytes_ = 0, overlay_ibo_bytes_ = 0;
  Mesh overlay_mesh_;
  std::vector<FrameItem> overlay_items_;
  int overlay_translucent_first_ = 0;  // first item of overlay_items_ that is translucent
  Eigen::Vector3d overlay_min_, overlay_max_;
  bool overlay_empty_ = true;
};

}  // namespace lb
