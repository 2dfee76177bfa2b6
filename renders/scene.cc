#include "renders/scene.h"

#define GL_GLEXT_PROTOTYPES 1
#include <GL/gl.h>
#include <GL/glext.h>

#include <Eigen/Geometry>
#include <cmath>
#include <numbers>

#include "renders/gl_context.h"
#include "renders/gl_util.h"
#include "renders/mesh.h"

namespace lb {
namespace {

constexpr const char* kBodyVertex = R"(#version 330 core
layout(location = 0) in vec3 a_pos;
layout(location = 1) in vec3 a_normal;
uniform mat4 u_model;
uniform mat4 u_view_proj;
out vec3 v_world;
out vec3 v_normal;
void main() {
  vec4 w = u_model * vec4(a_pos, 1.0);
  v_world = w.xyz;
  v_normal = mat3(u_model) * a_normal;
  gl_Position = u_view_proj * w;
}
)";

// Key + fill + rim directional lights over a sky/ground hemisphere ambient, Blinn-Phong
// highlight from the key light. u_mode 0: lit; 1: flat colour (unlit, shadows). u_fade_on:
// lit surfaces fade into the background with distance as the ground does (road ribbons).
constexpr const char* kBodyFragment = R"(#version 330 core
in vec3 v_world;
in vec3 v_normal;
uniform vec4 u_color;
uniform vec3 u_eye;
uniform vec3 u_key;
uniform vec3 u_fill;
uniform int u_mode;
uniform int u_fade_on;
uniform vec2 u_fade_center;
uniform vec2 u_fade;
uniform vec3 u_background;
uniform vec3 u_up;
out vec4 frag;
void main() {
  if (u_mode != 0) {
    frag = u_color;
    return;
  }
  vec3 n = normalize(v_normal);
  vec3 v = normalize(u_eye - v_world);
  if (dot(n, v) < 0.0) n = -n;
  float key = max(dot(n, u_key), 0.0);
  float fill = max(dot(n, u_fill), 0.0);
  float hemi = 0.5 + 0.5 * dot(n, u_up);
  vec3 ambient = mix(vec3(0.30, 0.29, 0.28), vec3(0.46, 0.47, 0.50), hemi);
  vec3 h = normalize(u_key + v);
  float spec = key > 0.0 ? pow(max(dot(n, h), 0.0), 48.0) * 0.20 : 0.0;
  float rim = pow(1.0 - max(dot(n, v), 0.0), 4.0) * 0.10;
  vec3 light = ambient + 0.55 * key * vec3(1.0, 0.97, 0.93) + 0.34 * fill * vec3(0.88, 0.93, 1.0);
  vec3 c = u_color.rgb * light + vec3(spec + rim);
  if (u_fade_on != 0) {
    c = mix(c, u_background, smoothstep(u_fade.x, u_fade.y, length(v_world.xy - u_fade_center)));
  }
  frag = vec4(c, u_color.a);
}
)";

constexpr const char* kGroundVertex = R"(#version 330 core
layout(location = 0) in vec2 a_xy;
uniform mat4 u_view_proj;
uniform mat3 u_basis;
uniform float u_z;
out vec2 v_xy;
void main() {
  v_xy = a_xy;
  gl_Position = u_view_proj * vec4(u_basis * vec3(a_xy, u_z), 1.0);
}
)";

// Anti-aliased grid lines from screen-space derivatives; minor lines fade out where they
// get denser than a few pixels; everything fades into the background with distance.
constexpr const char* kGroundFragment = R"(#version 330 core
in vec2 v_xy;
uniform vec3 u_ground;
uniform vec3 u_minor_color;
uniform vec3 u_major_color;
uniform vec3 u_background;
uniform float u_minor;
uniform float u_major;
uniform int u_grid;
uniform vec2 u_center;
uniform vec2 u_fade;
out vec4 frag;
float Line(vec2 p, float spacing, out float density) {
  vec2 q = p / spacing;
  vec2 w = fwidth(q);
  density = max(w.x, w.y);
  vec2 g = abs(fract(q - 0.5) - 0.5) / max(w, vec2(1e-6));
  return 1.0 - min(min(g.x, g.y), 1.0);
}
void main() {
  vec3 c = u_ground;
  if (u_grid != 0) {
    float dmin, dmaj;
    float minor = Line(v_xy, u_minor, dmin) * (1.0 - smoothstep(0.15, 0.4, dmin));
    float major = Line(v_xy, u_major, dmaj) * (1.0 - smoothstep(0.3, 0.7, dmaj));
    c = mix(c, u_minor_color, minor);
    c = mix(c, u_major_color, major);
  }
  float fade = smoothstep(u_fade.x, u_fade.y, length(v_xy - u_center));
  frag = vec4(mix(c, u_background, fade), 1.0);
}
)";

Eigen::Matrix4d PoseMatrix(const Pose& p) {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.block<3, 3>(0, 0) = p.orientation.toRotationMatrix();
  m.block<3, 1>(0, 3) = p.position;
  return m;
}

// Direction towards a light at azimuth/elevation (degrees).
Eigen::Vector3d LightDir(double azimuth, double elevation) {
  const double d = std::numbers::pi / 180;
  return Eigen::Vector3d(std::cos(elevation * d) * std::cos(azimuth * d),
                         std::cos(elevation * d) * std::sin(azimuth * d), std::sin(elevation * d));
}

}  // namespace

struct SceneRenderer::Programs {
  gl::Program body, ground;
  int b_model, b_view_proj, b_color, b_eye, b_key, b_fill, b_mode, b_fade_on, b_fade_center,
      b_fade, b_background, b_up;
  int g_view_proj, g_basis, g_z, g_ground, g_minor_color, g_major_color, g_background, g_minor,
      g_major, g_grid, g_center, g_fade;
};

// The static layer of one viewport size: multisampled (what moving bodies are drawn over),
// its resolved copy (what the frame starts from), and the multisampled work target.
struct SceneRenderer::Layer {
  int width = 0, height = 0;
  std::unique_ptr<RenderTarget> still_ms, still, work;
};

SceneRenderer::SceneRenderer(const ModelSpec& spec, int width, int height, int samples,
                             SceneStyle style, std::vector<RoadProfile> roads)
    : spec_(spec),
      style_(style),
      width_(width),
      height_(height),
      samples_(samples > 1 ? std::min(samples, MaxSamples()) : 0),
      roads_(std::move(roads)) {
  bounds_ = ComputeSceneBounds(spec_, style_.up);
  to_display_ = WorldToDisplay(bounds_.up);
  // World axes at the origin would stand inside a road slab (the road is the ground).
  if (!spec_.roads.empty()) style_.axes = false;
  roads_.resize(spec_.roads.size());
  // The ground lies under every road slab: below the lowest recorded road value.
  for (size_t i = 0; i < spec_.roads.size(); ++i) {
    const RoadVisualSpec& road = spec_.roads[i];
    const double bottom =
        road.contact.z() + std::min(0.0, roads_[i].Lowest()) - RoadSlabDepth(road);
    bounds_.ground_z = std::min(bounds_.ground_z, bottom);
    bounds_.min.z() = std::min(bounds_.min.z(), bounds_.ground_z);
  }
  camera_ = FrameBounds(bounds_, static_cast<double>(width) / std::max(height, 1));
  const double r = std::max(bounds_.radius(), 1e-3);
  for (ScenePlane& plane : style_.planes) {
    if (!(plane.size > 0)) plane.size = r;
    plane.normal = plane.normal.norm() > 1e-12 ? plane.normal.normalized()
                                                : Eigen::Vector3d::UnitZ();
  }

  // One vertex/index buffer for every visual and the axes; one draw per item.
  Mesh all;
  auto add_item = [&](const Mesh& m, int body, const Eigen::Vector4d& rgba, bool shadow,
                      const VisualSpec& box) {
    Item item;
    item.body = body;
    item.first = static_cast<int>(all.indices.size());
    item.count = static_cast<int>(m.indices.size());
    item.rgba = rgba;
    item.casts_shadow = shadow;
    VisualCorners(box, item.corners);
    all.Append(m, Pose{});
    items_.push_back(item);
  };
  for (const VisualSpec& v : spec_.visuals) add_item(VisualMesh(v), v.body, v.rgba, true, v);
  if (style_.axes) {
    const double length = style_.axis_length > 0 ? style_.axis_length : 0.25 * r;
    axis_length_ = length;
    const double t = 0.035 * length;
    const Eigen::Vector4d colors[3] = {
        {0.86, 0.22, 0.20, 1}, {0.20, 0.66, 0.28, 1}, {0.22, 0.38, 0.88, 1}};
    for (int a = 0; a < 3; ++a) {
      VisualSpec box;
      box.body = -1;
      box.shape = Shape::kBox;
      box.size = Eigen::Vector3d::Constant(t);
      box.size[a] = length;
      box.pose.position[a] = 0.5 * length;
      // On the ground under the origin; the horizontal axes lie on it.
      const bool vertical = std::abs(bounds_.up[a]) > 0.99;
      box.pose.position += (bounds_.ground_z + (vertical ? 0.0 : 0.5 * t)) * bounds_.up;
      add_item(VisualMesh(box), -1, colors[a], false, box);
    }
  }
  glGenVertexArrays(1, &vao_);
  glBindVertexArray(vao_);
  glGenBuffers(1, &vbo_);
  glBindBuffer(GL_ARRAY_BUFFER, vbo_);
  glBufferData(GL_ARRAY_BUFFER, all.vertices.size() * sizeof(float), all.vertices.data(),
               GL_STATIC_DRAW);
  glGenBuffers(1, &ibo_);
  glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, ibo_);
  glBufferData(GL_ELEMENT_ARRAY_BUFFER, all.indices.size() * sizeof(uint32_t), all.indices.data(),
               GL_STATIC_DRAW);
  glEnableVertexAttribArray(0);
  glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 6 * sizeof(float), nullptr);
  glEnableVertexAttribArray(1);
  glVertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, 6 * sizeof(float),
                        reinterpret_cast<void*>(3 * sizeof(float)));

  // The ground: a square around the model (display frame: up is +z), faded out well inside
  // its edges.
  const Eigen::Vector3d c = to_display_ * bounds_.center();
  const float e = static_cast<float>(6 * r);
  const float cx = static_cast<float>(c.x()), cy = static_cast<float>(c.y());
  const float quad[] = {cx - e, cy - e, cx + e, cy - e, cx + e, cy + e,
                        cx - e, cy - e, cx + e, cy + e, cx - e, cy + e};
  glGenVertexArrays(1, &ground_vao_);
  glBindVertexArray(ground_vao_);
  glGenBuffers(1, &ground_vbo_);
  glBindBuffer(GL_ARRAY_BUFFER, ground_vbo_);
  glBufferData(GL_ARRAY_BUFFER, sizeof quad, quad, GL_STATIC_DRAW);
  glEnableVertexAttribArray(0);
  glVertexAttribPointer(0, 2, GL_FLOAT, GL_FALSE, 2 * sizeof(float), nullptr);
  glBindVertexArray(0);

  // Links and roads: one dynamic buffer pair sized from a first build (the vertex and index
  // counts do not change between frames); Draw() overwrites it in place.
  if (has_frame_items()) {
    UpdateFrameItems(std::vector<Pose>(spec_.bodies.size()), 0);
  }

  // Grid spacing: a power of ten below half the scene radius, major lines every 5.
  minor_ = std::pow(10.0, std::floor(std::log10(0.5 * r)));
  major_ = 5 * minor_;

  programs_ = std::make_unique<Programs>();
  Programs& p = *programs_;
  p.body = gl::Program("scene bodies", kBodyVertex, kBodyFragment);
  p.b_model = p.body.Uniform("u_model");
  p.b_view_proj = p.body.Uniform("u_view_proj");
  p.b_color = p.body.Uniform("u_color");
  p.b_eye = p.body.Uniform("u_eye");
  p.b_key = p.body.Uniform("u_key");
  p.b_fill = p.body.Uniform("u_fill");
  p.b_mode = p.body.Uniform("u_mode");
  p.b_fade_on = p.body.Uniform("u_fade_on");
  p.b_fade_center = p.body.Uniform("u_fade_center");
  p.b_fade = p.body.Uniform("u_fade");
  p.b_background = p.body.Uniform("u_background");
  p.b_up = p.body.Uniform("u_up");
  p.ground = gl::Program("scene ground", kGroundVertex, kGroundFragment);
  p.g_view_proj = p.ground.Uniform("u_view_proj");
  p.g_basis = p.ground.Uniform("u_basis");
  p.g_z = p.ground.Uniform("u_z");
  p.g_ground = p.ground.Uniform("u_ground");
  p.g_minor_color = p.ground.Uniform("u_minor_color");
  p.g_major_color = p.ground.Uniform("u_major_color");
  p.g_background = p.ground.Uniform("u_background");
  p.g_minor = p.ground.Uniform("u_minor");
  p.g_major = p.ground.Uniform("u_major");
  p.g_grid = p.ground.Uniform("u_grid");
  p.g_center = p.ground.Uniform("u_center");
  p.g_fade = p.ground.Uniform("u_fade");
  SetCamera(camera_);
  gl::CheckError("SceneRenderer setup");
}

SceneRenderer::~SceneRenderer() {
  target_.reset();
  layer_.reset();
  programs_.reset();
  const GLuint buffers[] = {vbo_,       ibo_,        ground_vbo_, frame_vbo_,
                            frame_ibo_, overlay_vbo_, overlay_ibo_};
  glDeleteBuffers(7, buffers);
  const GLuint arrays[] = {vao_, ground_vao_, frame_vao_, overlay_vao_};
  glDeleteVertexArrays(4, arrays);
}

void SceneRenderer::SetCamera(const Camera& camera) {
  camera_ = camera;
  layer_.reset();
  // Lights follow the camera's azimuth so every view is lit from its front left (display
  // frame: up is +z; the lights are kept in world coordinates).
  const Eigen::Vector3d to_eye = to_display_ * (camera_.eye - camera_.target);
  const double cam_az = std::atan2(to_eye.y(), to_eye.x()) * 180 / std::numbers::pi;
  const Eigen::Vector3d key_display = LightDir(cam_az + 40, 62);
  key_light_ = to_display_.transpose() * key_display;
  fill_light_ = to_display_.transpose() * LightDir(cam_az - 30, 15);
  // Planar projection along the key light onto the ground, just above it (display frame),
  // conjugated into the world frame.
  const Eigen::Vector3d& k = key_display;
  const double g = bounds_.ground_z;
  shadow_matrix_.setIdentity();
  shadow_matrix_(0, 2) = -k.x() / k.z();
  shadow_matrix_(1, 2) = -k.y() / k.z();
  shadow_matrix_(0, 3) = g * k.x() / k.z();
  shadow_matrix_(1, 3) = g * k.y() / k.z();
  shadow_matrix_(2, 2) = 0;
  shadow_matrix_(2, 3) = g + 1e-3 * std::max(bounds_.radius(), 1e-3);
  Eigen::Matrix4d r = Eigen::Matrix4d::Identity();
  r.block<3, 3>(0, 0) = to_display_;
  shadow_matrix_ = r.transpose() * shadow_matrix_ * r;
}

bool SceneRenderer::moving(const Item& item) const {
  return item.body >= 0 && item.body < static_cast<int>(spec_.bodies.size());
}

void SceneRenderer::Render(const std::vector<Pose>& body_poses, Image* out, double t) {
  if (!target_) target_ = std::make_unique<RenderTarget>(width_, height_, 0);
  Draw(body_poses, target_.get(), Viewport{0, 0, width_, height_}, t);
  target_->ReadRgba(out);
}

void SceneRenderer::DrawItems(const std::vector<Pose>& poses, const Eigen::Matrix4d& view_proj,
                              bool shadow_pass, bool moving_items) {
  const Programs& p = *programs_;
  gl::SetMatrix(p.b_view_proj, view_proj);
  glBindVertexArray(vao_);
  // Coplanar faces of two visuals (a tool flush with its link) would z-fight: each later
  // visual is pushed back by a few depth units, so the one listed first wins.
  if (!shadow_pass) glEnable(GL_POLYGON_OFFSET_FILL);
  for (size_t i = 0; i < items_.size(); ++i) {
    const Item& item = items_[i];
    if (moving(item) != moving_items) continue;
    if (shadow_pass && !item.casts_shadow) continue;
    if (!shadow_pass) glPolygonOffset(0.0f, 4.0f * static_cast<float>(i));
    const bool has_pose = moving(item) && item.body < static_cast<int>(poses.size());
    gl::SetMatrix(p.b_model, has_pose ? PoseMatrix(poses[item.body]) : Eigen::Matrix4d::Identity());
    if (!shadow_pass) gl::SetVec4(p.b_color, item.rgba);
    glDrawElements(GL_TRIANGLES, item.count, GL_UNSIGNED_INT,
                   reinterpret_cast<void*>(item.first * sizeof(uint32_t)));
  }
  if (moving_items && has_frame_items()) DrawFrameItems(shadow_pass);
  glDisable(GL_POLYGON_OFFSET_FILL);
}

void SceneRenderer::BuildFrameMesh(const std::vector<Pose>& poses, double t, Mesh* mesh,
                                   std::vector<FrameItem>* items) const {
  mesh->vertices.clear();
  mesh->indices.clear();
  items->clear();
  const auto add = [&](const Eigen::Vector4d& rgba, bool road, const auto& append) {
    FrameItem item;
    item.first = static_cast<int>(mesh->indices.size());
    append();
    item.count = static_cast<int>(mesh->indices.size()) - item.first;
    item.rgba = rgba;
    item.road = road;
    items->push_back(item);
  };
  for (const LinkVisualSpec& link : spec_.links) {
    Eigen::Vector3d a, b;
    LinkEnds(link, poses, &a, &b);
    add(link.rgba, false, [&] { AppendLinkMesh(link, a, b, mesh); });
  }
  for (size_t i = 0; i < spec_.roads.size(); ++i) {
    const RoadVisualSpec& road = spec_.roads[i];
    add(road.rgba, true,
        [&] { AppendRoadMesh(road, roads_[i], t, bounds_.ground_z, mesh); });
  }
}

Mesh SceneRenderer::FrameMesh(const std::vector<Pose>& body_poses, double t) const {
  Mesh mesh;
  std::vector<FrameItem> items;
  BuildFrameMesh(body_poses, t, &mesh, &items);
  return mesh;
}

void SceneRenderer::UpdateFrameItems(const std::vector<Pose>& poses, double t) {
  BuildFrameMesh(poses, t, &frame_mesh_, &frame_items_);
  frame_mesh_empty_ = frame_mesh_.vertex_count() == 0;
  frame_min_ = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  frame_max_ = -frame_min_;
  for (int i = 0; i < frame_mesh_.vertex_count(); ++i) {
    const float* v = &frame_mesh_.vertices[6 * i];
    const Eigen::Vector3d p(v[0], v[1], v[2]);
    frame_min_ = frame_min_.cwiseMin(p);
    frame_max_ = frame_max_.cwiseMax(p);
  }
  if (frame_vao_ == 0) {
    glGenVertexArrays(1, &frame_vao_);
    glGenBuffers(1, &frame_vbo_);
    glGenBuffers(1, &frame_ibo_);
    glBindVertexArray(frame_vao_);
    glBindBuffer(GL_ARRAY_BUFFER, frame_vbo_);
    glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, frame_ibo_);
    glEnableVertexAttribArray(0);
    glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 6 * sizeof(float), nullptr);
    glEnableVertexAttribArray(1);
    glVertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, 6 * sizeof(float),
                          reinterpret_cast<void*>(3 * sizeof(float)));
  }
  glBindVertexArray(frame_vao_);
  // Written in place; the storage is (re)specified only when the mesh outgrows it, which the
  // fixed vertex counts of links and roads never do after the first build.
  const size_t vbytes = frame_mesh_.vertices.size() * sizeof(float);
  const size_t ibytes = frame_mesh_.indices.size() * sizeof(uint32_t);
  glBindBuffer(GL_ARRAY_BUFFER, frame_vbo_);
  if (vbytes > frame_vbo_bytes_) {
    glBufferData(GL_ARRAY_BUFFER, vbytes, frame_mesh_.vertices.data(), GL_DYNAMIC_DRAW);
    frame_vbo_bytes_ = vbytes;
  } else if (vbytes > 0) {
    glBufferSubData(GL_ARRAY_BUFFER, 0, vbytes, frame_mesh_.vertices.data());
  }
  if (ibytes > frame_ibo_bytes_) {
    glBufferData(GL_ELEMENT_ARRAY_BUFFER, ibytes, frame_mesh_.indices.data(), GL_DYNAMIC_DRAW);
    frame_ibo_bytes_ = ibytes;
  } else if (ibytes > 0) {
    glBufferSubData(GL_ELEMENT_ARRAY_BUFFER, 0, ibytes, frame_mesh_.indices.data());
  }
  glBindVertexArray(0);
}

void SceneRenderer::DrawFrameItems(bool shadow_pass) {
  const Programs& p = *programs_;
  glBindVertexArray(frame_vao_);
  gl::SetMatrix(p.b_model, Eigen::Matrix4d::Identity());  // the frame mesh is in world frame
  for (size_t k = 0; k < frame_items_.size(); ++k) {
    const FrameItem& item = frame_items_[k];
    if (shadow_pass && item.road) continue;  // the road is the ground: no shadow
    const bool fade = !shadow_pass && item.road && style_.lighting;
    if (!shadow_pass) {
      glPolygonOffset(0.0f, 4.0f * static_cast<float>(items_.size() + k));
      gl::SetVec4(p.b_color, item.rgba);
    }
    if (fade) glUniform1i(p.b_fade_on, 1);
    glDrawElements(GL_TRIANGLES, item.count, GL_UNSIGNED_INT,
                   reinterpret_cast<void*>(item.first * sizeof(uint32_t)));
    if (fade) glUniform1i(p.b_fade_on, 0);
  }
  glBindVertexArray(vao_);
}

void SceneRenderer::BuildOverlayMesh(int viewport_height, Mesh* mesh,
                                     std::vector<FrameItem>* items, int* translucent_first) const {
  mesh->vertices.clear();
  mesh->indices.clear();
  items->clear();
  const auto begin = [&](const Eigen::Vector4d& rgba) {
    FrameItem item;
    item.first = static_cast<int>(mesh->indices.size());
    item.rgba = rgba;
    items->push_back(item);
  };
  const auto end = [&] {
    items->back().count = static_cast<int>(mesh->indices.size()) - items->back().first;
  };
  const auto quad = [&](const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                        const Eigen::Vector3d& c, const Eigen::Vector3d& d,
                        const Eigen::Vector3d& n) {
    const uint32_t ia = mesh->Add(a, n), ib = mesh->Add(b, n), ic = mesh->Add(c, n),
                   id = mesh->Add(d, n);
    mesh->Triangle(ia, ib, ic);
    mesh->Triangle(ia, ic, id);
  };
  // Polylines: one screen-facing quad per segment, half the line width wide on each side at
  // the segment ends' depths (world metres per pixel = depth * 2 tan(fov / 2) / height).
  const Eigen::Vector3d eye = camera_.eye;
  const Eigen::Vector3d forward = (camera_.target - camera_.eye).normalized();
  const double metres_per_px_per_depth =
      2 * std::tan(camera_.fov_deg * std::numbers::pi / 360) / std::max(viewport_height, 1);
  for (const ScenePolyline& line : polylines_) {
    if (line.points.size() < 2) continue;
    begin(line.rgba);
    for (size_t i = 0; i + 1 < line.points.size(); ++i) {
      const Eigen::Vector3d& a = line.points[i];
      const Eigen::Vector3d& b = line.points[i + 1];
      const Eigen::Vector3d d = b - a;
      if (d.squaredNorm() < 1e-24) continue;
      Eigen::Vector3d side = d.cross(0.5 * (a + b) - eye);
      if (side.norm() < 1e-15) continue;  // seen end-on
      side.normalize();
      const double half = 0.5 * line.width_px * metres_per_px_per_depth;
      const double ha = half * std::max((a - eye).dot(forward), 1e-6);
      const double hb = half * std::max((b - eye).dot(forward), 1e-6);
      const Eigen::Vector3d n = (eye - a).normalized();
      quad(a - ha * side, b - hb * side, b + hb * side, a + ha * side, n);
    }
    end();
  }
  // Planes: the outlines (opaque, a darker shade), then the fills inside them (translucent).
  const auto basis = [](const ScenePlane& plane, Eigen::Vector3d* u, Eigen::Vector3d* v) {
    const Eigen::Vector3d& n = plane.normal;
    Eigen::Index axis;
    n.cwiseAbs().minCoeff(&axis);
    *u = n.cross(Eigen::Vector3d::Unit(axis)).normalized();
    *v = n.cross(*u);
  };
  for (const ScenePlane& plane : style_.planes) {
    Eigen::Vector3d u, v;
    basis(plane, &u, &v);
    const double h = 0.5 * plane.size, w = PlaneOutlineWidth(plane.size);
    const Eigen::Vector3d& c = plane.point;
    begin(Eigen::Vector4d(0.6 * plane.rgba.x(), 0.6 * plane.rgba.y(), 0.6 * plane.rgba.z(), 1));
    const Eigen::Vector3d su[4] = {u, v, -u, -v}, sv[4] = {v, -u, -v, u};
    for (int k = 0; k < 4; ++k) {
      // Side k: from corner (su + sv) h to (su - sv) h, inner edge at h - w.
      const Eigen::Vector3d o1 = c + h * (su[k] + sv[k]), o2 = c + h * (su[k] - sv[k]);
      const Eigen::Vector3d i1 = c + (h - w) * (su[k] + sv[k]),
                            i2 = c + (h - w) * (su[k] - sv[k]);
      quad(o1, o2, i2, i1, plane.normal);
    }
    end();
  }
  if (translucent_first) *translucent_first = static_cast<int>(items->size());
  for (const ScenePlane& plane : style_.planes) {
    Eigen::Vector3d u, v;
    basis(plane, &u, &v);
    const double h = 0.5 * plane.size - PlaneOutlineWidth(plane.size);
    const Eigen::Vector3d& c = plane.point;
    begin(plane.rgba);
    quad(c - h * u - h * v, c + h * u - h * v, c + h * u + h * v, c - h * u + h * v,
         plane.normal);
    end();
  }
}

Mesh SceneRenderer::OverlayMesh(int viewport_height, int* translucent_first) const {
  Mesh mesh;
  std::vector<FrameItem> items;
  int first = 0;
  BuildOverlayMesh(viewport_height, &mesh, &items, &first);
  if (translucent_first) {
    *translucent_first = first < static_cast<int>(items.size())
                             ? items[first].first
                             : static_cast<int>(mesh.indices.size());
  }
  return mesh;
}

void SceneRenderer::UpdateOverlay(int viewport_height) {
  BuildOverlayMesh(viewport_height, &overlay_mesh_, &overlay_items_,
                   &overlay_translucent_first_);
  overlay_empty_ = overlay_mesh_.vertex_count() == 0;
  overlay_min_ = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  overlay_max_ = -overlay_min_;
  for (int i = 0; i < overlay_mesh_.vertex_count(); ++i) {
    const float* v = &overlay_mesh_.vertices[6 * i];
    const Eigen::Vector3d p(v[0], v[1], v[2]);
    overlay_min_ = overlay_min_.cwiseMin(p);
    overlay_max_ = overlay_max_.cwiseMax(p);
  }
  if (overlay_empty_) return;
  if (overlay_vao_ == 0) {
    glGenVertexArrays(1, &overlay_vao_);
    glGenBuffers(1, &overlay_vbo_);
    glGenBuffers(1, &overlay_ibo_);
    glBindVertexArray(overlay_vao_);
    glBindBuffer(GL_ARRAY_BUFFER, overlay_vbo_);
    glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, overlay_ibo_);
    glEnableVertexAttribArray(0);
    glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 6 * sizeof(float), nullptr);
    glEnableVertexAttribArray(1);
    glVertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, 6 * sizeof(float),
                          reinterpret_cast<void*>(3 * sizeof(float)));
  }
  glBindVertexArray(overlay_vao_);
  // A trace grows every frame: the storage doubles when outgrown (rendering runs after the
  // simulation, never in the step loop).
  const size_t vbytes = overlay_mesh_.vertices.size() * sizeof(float);
  const size_t ibytes = overlay_mesh_.indices.size() * sizeof(uint32_t);
  glBindBuffer(GL_ARRAY_BUFFER, overlay_vbo_);
  if (vbytes > overlay_vbo_bytes_) {
    overlay_vbo_bytes_ = std::max(vbytes, 2 * overlay_vbo_bytes_);
    glBufferData(GL_ARRAY_BUFFER, overlay_vbo_bytes_, nullptr, GL_DYNAMIC_DRAW);
  }
  glBufferSubData(GL_ARRAY_BUFFER, 0, vbytes, overlay_mesh_.vertices.data());
  if (ibytes > overlay_ibo_bytes_) {
    overlay_ibo_bytes_ = std::max(ibytes, 2 * overlay_ibo_bytes_);
    glBufferData(GL_ELEMENT_ARRAY_BUFFER, overlay_ibo_bytes_, nullptr, GL_DYNAMIC_DRAW);
  }
  glBufferSubData(GL_ELEMENT_ARRAY_BUFFER, 0, ibytes, overlay_mesh_.indices.data());
  glBindVertexArray(0);
}

void SceneRenderer::DrawOverlay() {
  if (overlay_empty_) return;
  const Programs& p = *programs_;
  glBindVertexArray(overlay_vao_);
  gl::SetMatrix(p.b_model, Eigen::Matrix4d::Identity());  // world frame
  glUniform1i(p.b_mode, 1);                                // flat colour
  // Pulled slightly towards the camera: a wall in the ground plane still shows.
  glEnable(GL_POLYGON_OFFSET_FILL);
  glPolygonOffset(0.0f, -4.0f);
  const auto draw = [&](const FrameItem& item) {
    gl::SetVec4(p.b_color, item.rgba);
    glDrawElements(GL_TRIANGLES, item.count, GL_UNSIGNED_INT,
                   reinterpret_cast<void*>(item.first * sizeof(uint32_t)));
  };
  // Opaque: traces and plane outlines.
  for (int k = 0; k < overlay_translucent_first_; ++k) draw(overlay_items_[k]);
  // Translucent fills after every opaque thing: blended, no depth writes, both sides.
  glEnable(GL_BLEND);
  glBlendFuncSeparate(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA, GL_ONE, GL_ONE_MINUS_SRC_ALPHA);
  glDepthMask(GL_FALSE);
  for (size_t k = overlay_translucent_first_; k < overlay_items_.size(); ++k) {
    draw(overlay_items_[k]);
  }
  glDepthMask(GL_TRUE);
  glDisable(GL_BLEND);
  glDisable(GL_POLYGON_OFFSET_FILL);
  glUniform1i(p.b_mode, style_.lighting ? 0 : 1);
  glBindVertexArray(vao_);
}

Eigen::Vector3d SceneRenderer::AxisTip(int a) const {
  const Eigen::Vector3d e = Eigen::Vector3d::Unit(a);
  const bool vertical = std::abs(bounds_.up[a]) > 0.99;
  return bounds_.ground_z * bounds_.up + (vertical ? 1.08 : 1.12) * axis_length() * e;
}

void SceneRenderer::SetFrameUniforms() {
  const Programs& p = *programs_;
  p.body.Use();
  gl::SetVec3(p.b_eye, camera_.eye);
  gl::SetVec3(p.b_key, key_light_);
  gl::SetVec3(p.b_fill, fill_light_);
  glUniform1i(p.b_fade_on, 0);
  const Eigen::Vector3d c = bounds_.center();
  glUniform2f(p.b_fade_center, static_cast<float>(c.x()), static_cast<float>(c.y()));
  const double r = std::max(bounds_.radius(), 1e-3);
  glUniform2f(p.b_fade, static_cast<float>(1.6 * r), static_cast<float>(4.5 * r));
  gl::SetVec3(p.b_background, style_.background);
  gl::SetVec3(p.b_up, bounds_.up);
}

void SceneRenderer::EnsureLayer(int w, int h) {
  if (layer_ && layer_->width == w && layer_->height == h) return;
  layer_ = std::make_unique<Layer>();
  Layer& l = *layer_;
  l.width = w;
  l.height = h;
  const int samples = samples_ > 1 ? samples_ : 0;
  l.still_ms = std::make_unique<RenderTarget>(w, h, samples);
  l.work = std::make_unique<RenderTarget>(w, h, samples);
  DrawStill(l.still_ms.get());
  if (samples > 0) {
    // The single-sampled copy: its own depth and stencil (llvmpipe does not resolve those in
    // a blit), the resolved colour of the multisampled layer (seamless around the bodies).
    l.still = std::make_unique<RenderTarget>(w, h, 0);
    DrawStill(l.still.get());
    CopyRect(*l.still_ms, PixelRect{0, 0, w, h}, *l.still, 0, 0, false);
  }
  gl::CheckError("SceneRenderer static layer");
}

void SceneRenderer::DrawStill(RenderTarget* target) {
  // Background, ground and grid, world-fixed shadows and visuals.
  const Programs& p = *programs_;
  RenderTarget& t = *target;
  const int w = t.width(), h = t.height();
  t.Bind();
  const Eigen::Vector3d& bg = style_.background;
  glClearColor(static_cast<float>(bg.x()), static_cast<float>(bg.y()), static_cast<float>(bg.z()),
               1.0f);
  glClearStencil(0);
  glClearDepth(1.0);
  glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT | GL_STENCIL_BUFFER_BIT);
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LEQUAL);
  glDepthMask(GL_TRUE);
  glDisable(GL_BLEND);
  glDisable(GL_CULL_FACE);
  const double aspect = static_cast<double>(w) / h;
  const Eigen::Matrix4d view_proj = ProjectionMatrix(camera_, aspect) * ViewMatrix(camera_);
  const double r = std::max(bounds_.radius(), 1e-3);
  if (style_.ground) {
    p.ground.Use();
    gl::SetMatrix(p.g_view_proj, view_proj);
    const Eigen::Matrix3f basis = to_display_.transpose().cast<float>();
    glUniformMatrix3fv(p.g_basis, 1, GL_FALSE, basis.data());
    glUniform1f(p.g_z, static_cast<float>(bounds_.ground_z));
    gl::SetVec3(p.g_ground, bg.cwiseProduct(Eigen::Vector3d(0.925, 0.925, 0.93)));
    gl::SetVec3(p.g_minor_color, bg * 0.85);
    gl::SetVec3(p.g_major_color, bg * 0.72);
    gl::SetVec3(p.g_background, bg);
    glUniform1f(p.g_minor, static_cast<float>(minor_));
    glUniform1f(p.g_major, static_cast<float>(major_));
    glUniform1i(p.g_grid, style_.grid ? 1 : 0);
    const Eigen::Vector3d c = to_display_ * bounds_.center();
    glUniform2f(p.g_center, static_cast<float>(c.x()), static_cast<float>(c.y()));
    glUniform2f(p.g_fade, static_cast<float>(1.6 * r), static_cast<float>(4.5 * r));
    glBindVertexArray(ground_vao_);
    glDrawArrays(GL_TRIANGLES, 0, 6);
  }
  SetFrameUniforms();
  const std::vector<Pose> none;
  if (casts_shadows()) DrawShadows(none, view_proj, false);
  glUniform1i(p.b_mode, style_.lighting ? 0 : 1);
  DrawItems(none, view_proj, false, false);
  glBindVertexArray(0);
  glDisable(GL_DEPTH_TEST);
}

PixelRect SceneRenderer::DirtyRect(const std::vector<Pose>& poses, int w, int h) const {
  const Viewport vp{0, 0, w, h};
  const Eigen::Matrix4d m = ProjectionMatrix(camera_, vp.aspect()) * ViewMatrix(camera_);
  double x0 = w, y0 = h, x1 = 0, y1 = 0;
  bool any = false;
  // Grows the rect by a world point's projection; false if the point is behind the camera
  // (then the body may cover anything).
  const auto add = [&](const Eigen::Vector3d& world) {
    const Eigen::Vector4d clip = m * world.homogeneous();
    if (!(clip.w() > 1e-9)) return false;
    const double px = 0.5 * (clip.x() / clip.w() + 1) * w;
    const double py = 0.5 * (1 - clip.y() / clip.w()) * h;
    x0 = std::min(x0, px);
    x1 = std::max(x1, px);
    y0 = std::min(y0, py);
    y1 = std::max(y1, py);
    any = true;
    return true;
  };
  for (const Item& item : items_) {
    if (!moving(item)) continue;
    const Pose body = item.body < static_cast<int>(poses.size()) ? poses[item.body] : Pose{};
    for (const Eigen::Vector3d& c : item.corners) {
      if (!add(body.Apply(c))) return PixelRect{0, 0, w, h};
    }
  }
  const auto add_box = [&](const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
    for (int i = 0; i < 8; ++i) {
      const Eigen::Vector3d c((i & 1) ? hi.x() : lo.x(), (i & 2) ? hi.y() : lo.y(),
                              (i & 4) ? hi.z() : lo.z());
      if (!add(c)) return false;
    }
    return true;
  };
  if (has_frame_items() && !frame_mesh_empty_ && !add_box(frame_min_, frame_max_)) {
    return PixelRect{0, 0, w, h};
  }
  if (has_overlay() && !overlay_empty_ && !add_box(overlay_min_, overlay_max_)) {
    return PixelRect{0, 0, w, h};
  }
  if (!any) return {};
  // Two pixels of margin for the multisample footprint and rounding.
  const int ix0 = std::max(0, static_cast<int>(std::floor(x0)) - 2);
  const int iy0 = std::max(0, static_cast<int>(std::floor(y0)) - 2);
  const int ix1 = std::min(w, static_cast<int>(std::ceil(x1)) + 2);
  const int iy1 = std::min(h, static_cast<int>(std::ceil(y1)) + 2);
  if (ix1 <= ix0 || iy1 <= iy0) return {};
  return PixelRect{ix0, iy0, ix1 - ix0, iy1 - iy0};
}

void SceneRenderer::DrawShadows(const std::vector<Pose>& poses, const Eigen::Matrix4d& view_proj,
                                bool moving) {
  // Planar shadows on the ground; the stencil lets every ground pixel darken once however many
  // shadows overlap.
  const Programs& p = *programs_;
  glUniform1i(p.b_mode, 1);
  glUniform4f(p.b_color, 0.10f, 0.11f, 0.14f, 0.20f);
  glEnable(GL_BLEND);
  glBlendFunc(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA);
  glEnable(GL_STENCIL_TEST);
  glStencilFunc(GL_EQUAL, 0, 0xFF);
  glStencilOp(GL_KEEP, GL_KEEP, GL_INCR);
  glDepthMask(GL_FALSE);
  DrawItems(poses, view_proj * shadow_matrix_, true, moving);
  glDepthMask(GL_TRUE);
  glDisable(GL_STENCIL_TEST);
  glDisable(GL_BLEND);
}

void SceneRenderer::DrawMoving(const std::vector<Pose>& poses, double aspect, bool shadows,
                               bool bodies) {
  const Programs& p = *programs_;
  const Eigen::Matrix4d view_proj = ProjectionMatrix(camera_, aspect) * ViewMatrix(camera_);
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LEQUAL);
  glDepthMask(GL_TRUE);
  glDisable(GL_CULL_FACE);
  SetFrameUniforms();
  if (shadows && casts_shadows()) DrawShadows(poses, view_proj, true);
  if (bodies) {
    glUniform1i(p.b_mode, style_.lighting ? 0 : 1);
    DrawItems(poses, view_proj, false, true);
    if (has_overlay()) DrawOverlay();
  }
  glBindVertexArray(0);
  glDisable(GL_DEPTH_TEST);
}

void SceneRenderer::Draw(const std::vector<Pose>& body_poses, RenderTarget* target,
                         const Viewport& vp, double t) {
  EnsureLayer(vp.width, vp.height);
  if (has_frame_items()) UpdateFrameItems(body_poses, t);
  if (has_overlay()) {
    UpdateOverlay(vp.height);
  } else {
    overlay_empty_ = true;
  }
  Layer& l = *layer_;
  const bool msaa = l.still != nullptr;
  RenderTarget& still = msaa ? *l.still : *l.still_ms;
  // The frame starts as the still layer, depth and stencil included.
  CopyRect(still, PixelRect{0, 0, vp.width, vp.height}, *target, vp.x, vp.y, true);
  target->Bind();
  const int gl_y = target->height() - vp.y - vp.height;
  glViewport(vp.x, gl_y, vp.width, vp.height);
  glEnable(GL_SCISSOR_TEST);
  glScissor(vp.x, gl_y, vp.width, vp.height);
  // Shadows straight into the frame (soft-edged and low-contrast, they need no MSAA); without
  // MSAA the bodies too.
  DrawMoving(body_poses, vp.aspect(), true, !msaa);
  glDisable(GL_SCISSOR_TEST);
  if (msaa) {
    // Bodies multisampled over a fresh copy of the still layer, inside their rectangle only
    // (with the shadows under them), resolved into the frame.
    const PixelRect dirty = DirtyRect(body_poses, vp.width, vp.height);
    if (!dirty.empty()) {
      CopyRect(*l.still_ms, dirty, *l.work, dirty.x, dirty.y, true);
      l.work->Bind();
      glEnable(GL_SCISSOR_TEST);
      glScissor(dirty.x, vp.height - dirty.y - dirty.height, dirty.width, dirty.height);
      DrawMoving(body_poses, vp.aspect(), true, true);
      glDisable(GL_SCISSOR_TEST);
      CopyRect(*l.work, dirty, *target, vp.x + dirty.x, vp.y + dirty.y, false);
    }
  }
  target->Bind();
}

bool SceneRenderer::HiddenByFixedVisuals(const Eigen::Vector3d& world) const {
  const Eigen::Vector3d origin = camera_.eye;
  const Eigen::Vector3d dir = world - origin;
  for (const Item& item : items_) {
    if (moving(item) || !item.casts_shadow) continue;  // bodies move; axes are thin
    // The item's box: corner 0 plus edges along corners 1, 2 and 4 (VisualCorners order).
    const Eigen::Vector3d c0 = item.corners[0];
    const Eigen::Vector3d e[3] = {item.corners[1] - c0, item.corners[2] - c0, item.corners[4] - c0};
    double lo = 0, hi = 0.999;  // along the ray, short of the point itself
    bool miss = false;
    for (int a = 0; a < 3 && !miss; ++a) {
      const double len2 = e[a].squaredNorm();
      if (len2 < 1e-18) continue;
      // Slab 0 <= (p - c0).e / |e|^2 <= 1 along this edge.
      const double p0 = (origin - c0).dot(e[a]) / len2, d = dir.dot(e[a]) / len2;
      if (std::abs(d) < 1e-15) {
        miss = p0 < 0 || p0 > 1;
        continue;
      }
      double t0 = (0 - p0) / d, t1 = (1 - p0) / d;
      if (t0 > t1) std::swap(t0, t1);
      lo = std::max(lo, t0);
      hi = std::min(hi, t1);
      miss = lo > hi;
    }
    if (!miss) return true;
  }
  return false;
}

Eigen::Vector2d SceneRenderer::ProjectPoint(const Eigen::Vector3d& world) const {
  return ProjectPoint(world, Viewport{0, 0, width_, height_});
}

Eigen::Vector2d SceneRenderer::ProjectPoint(const Eigen::Vector3d& world,
                                            const Viewport& viewport) const {
  return ProjectToViewport(camera_, viewport, world).head<2>();
}

}  // namespace lb
