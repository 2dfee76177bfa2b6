/// The ODE backend of the Plant seam: maximal coordinates (one free rigid body per spec body,
/// held together by hinge and slider constraints), stepped with the direct solver dWorldStep.
/// Loop closures are ball or hinge joints built at the spec's assembled initial configuration.
/// See models/ode/README.md for the mapping and every default set here.

#include <fmt/format.h>
#include <ode/ode.h>

#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <memory>
#include <mutex>
#include <numbers>
#include <string>
#include <vector>

#include "bench/core/error.h"
#include "models/engines.h"
#include "models/kinematics.h"
#include "models/model_spec.h"
#include "models/plant.h"

#ifndef LB_ODE_VERSION
#define LB_ODE_VERSION "unknown"
#endif

namespace lb {
namespace {

constexpr double kPi = std::numbers::pi;

/// ODE reports errors (dError: bad arguments) and internal errors (dDebug: failed internal
/// assertions) through handlers and then calls exit(1) / abort() if the handler returns. Ours
/// never return: they throw ConfigError with ODE's message, so a misuse while building a plant
/// is a clear configuration error instead of a dead process. (ODE is C++ and unwinds.)
[[noreturn]] void ThrowOdeError(const char* kind, int num, const char* msg, va_list ap) {
  char text[1024];
  std::vsnprintf(text, sizeof(text), msg, ap);
  throw ConfigError(fmt::format("ODE {} {}: {}", kind, num, text));
}
void OdeErrorHandler(int num, const char* msg, va_list ap) { ThrowOdeError("error", num, msg, ap); }
void OdeDebugHandler(int num, const char* msg, va_list ap) {
  ThrowOdeError("internal error", num, msg, ap);
}
/// dMessage is a non-fatal warning (e.g. an LCP solver notice); ODE continues after it.
void OdeMessageHandler(int num, const char* msg, va_list ap) {
  char text[1024];
  std::vsnprintf(text, sizeof(text), msg, ap);
  std::fprintf(stderr, "loopbench: ODE message %d: %s\n", num, text);
}

/// Initialises ODE once per process (thread-safe) and routes its handlers. dCloseODE is
/// registered with std::atexit from inside the same call_once, i.e. before any ODE plant
/// exists: it therefore runs after every plant with static storage has been destroyed and never
/// while a plant is in use; plants still alive on the heap at exit are abandoned with the
/// process. It is never called earlier, since other plants (other threads) may exist.
void InitOdeOnce() {
  static std::once_flag once;
  std::call_once(once, [] {
    dSetErrorHandler(&OdeErrorHandler);
    dSetDebugHandler(&OdeDebugHandler);
    dSetMessageHandler(&OdeMessageHandler);
    if (!dInitODE2(0)) throw ConfigError("ODE: dInitODE2(0) failed");
    std::atexit(&dCloseODE);
  });
  // Per-thread ODE data (collision caches); idempotent, cheap after the first call.
  if (!dAllocateODEDataForThread(dAllocateMaskAll)) {
    throw ConfigError("ODE: dAllocateODEDataForThread failed");
  }
}

/// Owns a dWorld: dWorldDestroy also destroys its bodies and the joints not in a joint group.
struct WorldDeleter {
  void operator()(dxWorld* world) const { dWorldDestroy(world); }
};


/// Wraps an angle difference to [-pi, pi].
double WrapToPi(double a) { return std::remainder(a, 2 * kPi); }

class OdePlant final : public Plant {
 public:
  OdePlant(const ModelSpec& spec, const OdeOptions& options, double step);

  std::string Describe() const override { return description_; }
  int num_q() const override { return n_; }
  double step() const override { return h_; }
  void SetState(const Eigen::Ref<const Eigen::VectorXd>& q,
                const Eigen::Ref<const Eigen::VectorXd>& v) override;
  void Step(const Eigen::Ref<const Eigen::VectorXd>& tau) override;
  void GetState(Eigen::Ref<Eigen::VectorXd> q, Eigen::Ref<Eigen::VectorXd> v) const override;
  void GetBodyPoses(std::vector<Pose>* poses) const override;

 private:
  /// Reads the wrapped hinge angles after the bodies moved and updates the multi-turn angles.
  void UnwrapAngles();
  /// Places every body at the kinematics of (q, v).
  void PlaceBodies(const Eigen::VectorXd& q, const Eigen::VectorXd& v);

  ModelSpec spec_;  // Bodies and joints only are used (kinematics for SetState).
  int n_ = 0;
  double h_ = 0;
  std::string description_;
  std::unique_ptr<dxWorld, WorldDeleter> world_;
  std::vector<dBodyID> bodies_;   // One per spec body; the ODE body origin is the spec COM.
  std::vector<dJointID> joints_;  // Hinge or slider per spec joint; body1 = child.
  // Multi-turn unwrapping of the hinge angles, which ODE reports in [-pi, pi]:
  // q = angle_[i], updated each step by the wrapped change of the raw reading.
  std::vector<double> angle_;
  std::vector<double> raw_angle_;  // Last dJointGetHingeAngle reading.
  bool failed_ = false;            // dWorldStep failed (out of memory): state reads NaN.
};

OdePlant::OdePlant(const ModelSpec& spec, const OdeOptions& options, double step)
    : n_(spec.num_joints()), h_(step) {
  spec_.name = spec.name;
  spec_.gravity = spec.gravity;
  spec_.bodies = spec.bodies;
  spec_.joints = spec.joints;
  bodies_.resize(n_);
  joints_.resize(n_);
  angle_.assign(n_, 0.0);
  raw_angle_.assign(n_, 0.0);

  world_.reset(dWorldCreate());
  dWorldID world = world_.get();
  dWorldSetGravity(world, spec.gravity.x(), spec.gravity.y(), spec.gravity.z());
  dWorldSetERP(world, options.erp);
  dWorldSetCFM(world, options.cfm);
  // Every default that changes the dynamics, set explicitly: no damping, no sleeping, no
  // angular speed clamp, single-threaded island processing (determinism).
  dWorldSetAutoDisableFlag(world, 0);
  dWorldSetDamping(world, 0, 0);
  dWorldSetLinearDampingThreshold(world, 0);
  dWorldSetAngularDampingThreshold(world, 0);
  dWorldSetMaxAngularSpeed(world, dInfinity);
  dWorldSetStepIslandsProcessingMaxThreadCount(world, 1);
  // Contact parameters (no contacts exist yet; set so a later contact starts from known values).
  dWorldSetContactMaxCorrectingVel(world, dInfinity);
  dWorldSetContactSurfaceLayer(world, 0);

  // Bodies at q = 0, in world frame. ODE requires the COM at the body origin: the ODE body sits
  // at the spec COM with the spec body frame's orientation, so the spec inertia (about the COM,
  // in the body frame) is the ODE inertia unchanged.
  const std::vector<Pose> poses = ForwardKinematics(spec, Eigen::VectorXd::Zero(n_));
  for (int i = 0; i < n_; ++i) {
    const BodySpec& b = spec.bodies[i];
    dBodyID body = dBodyCreate(world);
    bodies_[i] = body;
    dMass mass;
    dMassSetParameters(&mass, b.mass, 0, 0, 0, b.inertia(0, 0), b.inertia(1, 1), b.inertia(2, 2),
                       b.inertia(0, 1), b.inertia(0, 2), b.inertia(1, 2));
    if (!dMassCheck(&mass)) {
      throw ConfigError(
          fmt::format("model '{}': body '{}': ODE rejects the mass properties", spec.name, b.name));
    }
    dBodySetMass(body, &mass);
    dBodySetDynamic(body);
    dBodySetAutoDisableFlag(body, 0);
    dBodySetDamping(body, 0, 0);
    dBodySetLinearDampingThreshold(body, 0);
    dBodySetAngularDampingThreshold(body, 0);
    dBodySetMaxAngularSpeed(body, dInfinity);
    dBodySetGyroscopicMode(body, 1);      // Keep the omega x I omega term.
    dBodySetFiniteRotationMode(body, 0);  // Infinitesimal rotation update (ODE's default).
    dBodySetGravityMode(body, 1);
    const Eigen::Vector3d com = poses[i].Apply(b.com);
    const Eigen::Quaterniond& r = poses[i].orientation;
    const dQuaternion quat = {r.w(), r.x(), r.y(), r.z()};
    dBodySetPosition(body, com.x(), com.y(), com.z());
    dBodySetQuaternion(body, quat);
    dBodySetLinearVel(body, 0, 0, 0);
    dBodySetAngularVel(body, 0, 0, 0);
  }

  // Joints, created with every body at q = 0: ODE takes the pose at creation (when the anchor
  // and axis are set) as the zero of the hinge angle and slider position, so q = 0 here is the
  // spec's q = 0. body1 = child, body2 = parent (0 = world): a positive effort acts on the
  // child along/about +axis and the reported angle/position/rate has the spec's sign.
  for (int i = 0; i < n_; ++i) {
    const JointSpec& j = spec.joints[i];
    const Pose parent = j.parent < 0 ? Pose{} : poses[j.parent];
    const Pose frame = parent * j.origin;  // Joint frame in world at q = 0.
    const Eigen::Vector3d axis = frame.orientation * j.axis;
    dBodyID parent_body = j.parent < 0 ? nullptr : bodies_[j.parent];
    dJointID joint = nullptr;
    switch (j.type) {
      case JointType::kRevolute:
        joint = dJointCreateHinge(world, nullptr);
        dJointAttach(joint, bodies_[i], parent_body);
        dJointSetHingeAnchor(joint, frame.position.x(), frame.position.y(), frame.position.z());
        dJointSetHingeAxis(joint, axis.x(), axis.y(), axis.z());
        // No motor, no stops: limits are not enforced (the spec says so), efforts come as
        // dJointAddHingeTorque.
        dJointSetHingeParam(joint, dParamFMax, 0);
        dJointSetHingeParam(joint, dParamLoStop, -dInfinity);
        dJointSetHingeParam(joint, dParamHiStop, dInfinity);
        break;
      case JointType::kPrismatic:
        joint = dJointCreateSlider(world, nullptr);
        dJointAttach(joint, bodies_[i], parent_body);
        dJointSetSliderAxis(joint, axis.x(), axis.y(), axis.z());
        dJointSetSliderParam(joint, dParamFMax, 0);
        dJointSetSliderParam(joint, dParamLoStop, -dInfinity);
        dJointSetSliderParam(joint, dParamHiStop, dInfinity);
        break;
      default:
        throw ConfigError(fmt::format(
            "model '{}': joint '{}': the ODE backend supports revolute and prismatic joints only",
            spec.name, j.name));
    }
    joints_[i] = joint;
  }

  description_ =
      fmt::format("ODE {} dWorldStep ({}), semi-implicit Euler, ERP = {:g}, CFM = {:g}, h = {:g} s",
                  LB_ODE_VERSION, dCheckConfiguration("ODE_double_precision") ? "double" : "single",
                  options.erp, options.cfm, h_);

  // Loop closures. ODE stores a joint's anchor and axis in each body's frame from the poses at
  // creation, so the bodies are first moved to the spec's initial configuration, where the
  // closures are assembled (the factory checks it): the anchor is p_a (= p_b), the axis u_a
  // (= u_b). The tree joints keep their zero references from q = 0.
  const Eigen::VectorXd q0 = InitialPositions(spec);
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(n_);
  std::string closures;
  if (!spec.closures.empty()) PlaceBodies(q0, zero);
  for (const ClosureSpec& c : spec.closures) {
    const Eigen::Vector3d anchor = ClosurePointA(spec, q0, c);
    dBodyID body_b = c.body_b < 0 ? nullptr : bodies_[c.body_b];
    dJointID joint = nullptr;
    if (c.type == ClosureType::kPoint) {
      joint = dJointCreateBall(world, nullptr);
      dJointAttach(joint, bodies_[c.body_a], body_b);
      dJointSetBallAnchor(joint, anchor.x(), anchor.y(), anchor.z());
      // A ball joint has its own ERP and CFM (initialised from the world's): set explicitly.
      dJointSetBallParam(joint, dParamERP, options.erp);
      // A planar loop closed by a point repeats one constraint in ODE's maximal coordinates
      // (the ball's row along the loop's joint axes duplicates the tree hinges' out-of-plane
      // rows); with the world CFM (1e-10) on it, loads across the plane split between the
      // duplicates through a nearly singular system and the turntable parallelogram lost 9 % of
      // its energy in 5 s at h = 1 ms. The default 1e-5 regularises the duplicate (energy error
      // first order again) for a sag of ~6e-8 m under the test loads (models/ode/README.md).
      dJointSetBallParam(joint, dParamCFM, options.closure_cfm);
    } else {
      const Eigen::Vector3d axis = ForwardKinematics(spec, q0)[c.body_a].orientation * c.axis_a;
      joint = dJointCreateHinge(world, nullptr);
      dJointAttach(joint, bodies_[c.body_a], body_b);
      dJointSetHingeAnchor(joint, anchor.x(), anchor.y(), anchor.z());
      dJointSetHingeAxis(joint, axis.x(), axis.y(), axis.z());
      // ODE gives a hinge's constraint rows the world ERP and CFM (it has no per-hinge CFM);
      // no motor, no stops.
      dJointSetHingeParam(joint, dParamFMax, 0);
      dJointSetHingeParam(joint, dParamLoStop, -dInfinity);
      dJointSetHingeParam(joint, dParamHiStop, dInfinity);
    }
    closures += fmt::format(
        "{}'{}' {}", closures.empty() ? "" : ", ", c.name,
        c.type == ClosureType::kPoint
            ? fmt::format("ball (ERP = {:g}, CFM = {:g})", options.erp, options.closure_cfm)
            : fmt::format("hinge (ERP = {:g}, CFM = {:g})", options.erp, options.cfm));
  }
  if (!closures.empty()) description_ += ", closures: " + closures;

  // One warm-up step, at the initial configuration (closures assembled), sizes ODE's step arena
  // so that Step does not allocate afterwards; the state is then reset to that configuration at
  // rest (joints keep their zero references).
  SetState(q0, zero);
  Step(zero);
  SetState(q0, zero);
}

void OdePlant::PlaceBodies(const Eigen::VectorXd& q, const Eigen::VectorXd& v) {
  const std::vector<Pose> poses = ForwardKinematics(spec_, q);
  // Spatial velocity of each body frame, recursively from the root: angular velocity w and
  // the velocity of the body frame origin, both in world.
  std::vector<Eigen::Vector3d> omega(n_), origin_velocity(n_);
  for (int i = 0; i < n_; ++i) {
    const JointSpec& j = spec_.joints[i];
    const bool has_parent = j.parent >= 0;
    const Pose parent = has_parent ? poses[j.parent] : Pose{};
    const Eigen::Vector3d w_parent = has_parent ? omega[j.parent] : Eigen::Vector3d::Zero();
    const Eigen::Vector3d v_parent =
        has_parent ? origin_velocity[j.parent] : Eigen::Vector3d::Zero();
    const Eigen::Vector3d axis = (parent * j.origin).orientation * j.axis;
    // The parent's motion carries the body frame origin as a point of the parent.
    Eigen::Vector3d vo = v_parent + w_parent.cross(poses[i].position - parent.position);
    Eigen::Vector3d w = w_parent;
    if (j.type == JointType::kRevolute) {
      w += axis * v[i];  // The body origin lies on the hinge axis: no extra linear velocity.
    } else {
      vo += axis * v[i];
    }
    omega[i] = w;
    origin_velocity[i] = vo;

    const Eigen::Vector3d com_offset = poses[i].orientation * spec_.bodies[i].com;
    const Eigen::Vector3d com = poses[i].position + com_offset;
    const Eigen::Vector3d com_velocity = vo + w.cross(com_offset);
    const Eigen::Quaterniond& r = poses[i].orientation;
    const dQuaternion quat = {r.w(), r.x(), r.y(), r.z()};
    dBodySetPosition(bodies_[i], com.x(), com.y(), com.z());
    dBodySetQuaternion(bodies_[i], quat);
    dBodySetLinearVel(bodies_[i], com_velocity.x(), com_velocity.y(), com_velocity.z());
    dBodySetAngularVel(bodies_[i], w.x(), w.y(), w.z());
    dBodySetForce(bodies_[i], 0, 0, 0);
    dBodySetTorque(bodies_[i], 0, 0, 0);
  }
}

void OdePlant::SetState(const Eigen::Ref<const Eigen::VectorXd>& q,
                        const Eigen::Ref<const Eigen::VectorXd>& v) {
  PlaceBodies(q, v);
  failed_ = false;
  // The hinge reading is q wrapped to [-pi, pi]; the multi-turn angle starts at q itself.
  for (int i = 0; i < n_; ++i) {
    if (spec_.joints[i].type != JointType::kRevolute) continue;
    raw_angle_[i] = dJointGetHingeAngle(joints_[i]);
    angle_[i] = q[i];
  }
}

void OdePlant::Step(const Eigen::Ref<const Eigen::VectorXd>& tau) {
  for (int i = 0; i < n_; ++i) {
    if (spec_.joints[i].type == JointType::kRevolute) {
      dJointAddHingeTorque(joints_[i], tau[i]);  // +tau on body1 (child), -tau on the parent.
    } else {
      dJointAddSliderForce(joints_[i], tau[i]);
    }
  }
  if (!dWorldStep(world_.get(), h_)) failed_ = true;  // Only on memory exhaustion.
  UnwrapAngles();
}

void OdePlant::UnwrapAngles() {
  // Assumes |dq| < pi per step (3142 rad/s at h = 1 ms).
  for (int i = 0; i < n_; ++i) {
    if (spec_.joints[i].type != JointType::kRevolute) continue;
    const double raw = dJointGetHingeAngle(joints_[i]);
    angle_[i] += WrapToPi(raw - raw_angle_[i]);
    raw_angle_[i] = raw;
  }
}

void OdePlant::GetState(Eigen::Ref<Eigen::VectorXd> q, Eigen::Ref<Eigen::VectorXd> v) const {
  if (failed_) {
    q.setConstant(std::numeric_limits<double>::quiet_NaN());
    v.setConstant(std::numeric_limits<double>::quiet_NaN());
    return;
  }
  for (int i = 0; i < n_; ++i) {
    const dJointID joint = joints_[i];
    if (spec_.joints[i].type == JointType::kRevolute) {
      q[i] = angle_[i];
      v[i] = dJointGetHingeAngleRate(joint);  // axis . (w_child - w_parent): exact.
      continue;
    }
    q[i] = dJointGetSliderPosition(joint);
    // dJointGetSliderPositionRate ignores the parent's rotation (it is axis . (v1 - v2));
    // the exact rate is axis . (v1 - v2 - w2 x (p1 - p2)).
    dVector3 axis;
    dJointGetSliderAxis(joint, axis);
    const dReal* p1 = dBodyGetPosition(bodies_[i]);
    const dReal* v1 = dBodyGetLinearVel(bodies_[i]);
    Eigen::Vector3d rel_velocity(v1[0], v1[1], v1[2]);
    const int p = spec_.joints[i].parent;
    if (p >= 0) {
      const dReal* p2 = dBodyGetPosition(bodies_[p]);
      const dReal* v2 = dBodyGetLinearVel(bodies_[p]);
      const dReal* w2 = dBodyGetAngularVel(bodies_[p]);
      const Eigen::Vector3d r(p1[0] - p2[0], p1[1] - p2[1], p1[2] - p2[2]);
      rel_velocity -=
          Eigen::Vector3d(v2[0], v2[1], v2[2]) + Eigen::Vector3d(w2[0], w2[1], w2[2]).cross(r);
    }
    v[i] = Eigen::Vector3d(axis[0], axis[1], axis[2]).dot(rel_velocity);
  }
}

void OdePlant::GetBodyPoses(std::vector<Pose>* poses) const {
  if (static_cast<int>(poses->size()) != n_) poses->resize(n_);
  for (int i = 0; i < n_; ++i) {
    const dReal* p = dBodyGetPosition(bodies_[i]);
    const dReal* r = dBodyGetQuaternion(bodies_[i]);  // (w, x, y, z)
    Pose& pose = (*poses)[i];
    pose.orientation = Eigen::Quaterniond(r[0], r[1], r[2], r[3]).normalized();
    // The ODE body origin is the COM: move back to the spec body frame.
    pose.position = Eigen::Vector3d(p[0], p[1], p[2]) - pose.orientation * spec_.bodies[i].com;
  }
}

}  // namespace

std::unique_ptr<Plant> MakeOdePlant(const ModelSpec& spec, const OdeOptions& options, double step) {
  spec.Validate();
  if (spec.bodies.empty()) {
    throw ConfigError(
        fmt::format("model '{}': the ODE backend needs at least one body", spec.name));
  }
  if (!(step > 0) || !std::isfinite(step)) {
    throw ConfigError(
        fmt::format("model '{}': physics step must be > 0 s, got {:g}", spec.name, step));
  }
  if (!(options.erp >= 0 && options.erp <= 1) || !(options.cfm >= 0) ||
      !std::isfinite(options.cfm) || !(options.closure_cfm >= 0) ||
      !std::isfinite(options.closure_cfm)) {
    throw ConfigError(
        fmt::format("ODE options: erp ({:g}) must be in [0, 1], cfm ({:g}) and closure_cfm "
                    "({:g}) finite and >= 0",
                    options.erp, options.cfm, options.closure_cfm));
  }
  RequireAssembledClosures(spec, "ODE");
  InitOdeOnce();
  if (dCheckConfiguration("ODE_double_precision") != (sizeof(dReal) == 8 ? 1 : 0)) {
    throw ConfigError(
        "ODE: the library's precision does not match the headers' dReal (rebuild against the "
        "installed libode-dev)");
  }
  // Joint armature: folded exactly into the body inertias, or refused (models/engines.h).
  return std::make_unique<OdePlant>(ArmatureFoldedSpec(spec, "ode"), options, step);
}

}  // namespace lb
