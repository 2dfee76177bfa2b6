/// The Bullet backend of the Plant seam: one btMultiBody (Featherstone articulated-body
/// algorithm, reduced coordinates) in a btMultiBodyDynamicsWorld, built generically from a
/// ModelSpec. Loop closures are btMultiBodyPoint2Point constraints solved with the multibody's
/// tree (a hinge closure: two of them along its axis). See models/bullet/README.md for the
/// mapping and every default set here.

#include <BulletCollision/BroadphaseCollision/btDbvtBroadphase.h>
#include <BulletCollision/CollisionDispatch/btCollisionDispatcher.h>
#include <BulletCollision/CollisionDispatch/btDefaultCollisionConfiguration.h>
#include <BulletDynamics/Featherstone/btMultiBody.h>
#include <BulletDynamics/Featherstone/btMultiBodyConstraintSolver.h>
#include <BulletDynamics/Featherstone/btMultiBodyDynamicsWorld.h>
#include <BulletDynamics/Featherstone/btMultiBodyInplaceSolverIslandCallback.h>
#include <BulletDynamics/Featherstone/btMultiBodyPoint2Point.h>
#include <LinearMath/btScalar.h>
#include <fmt/format.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "bench/core/error.h"
#include "models/engines.h"
#include "models/kinematics.h"
#include "models/model_spec.h"
#include "models/plant.h"

namespace lb {
namespace {

// pkg-config bullet-float64 defines BT_USE_DOUBLE_PRECISION; a float btScalar here would be a
// silent ABI mismatch with the float64 libraries.
static_assert(sizeof(btScalar) == 8, "build against pkg-config bullet-float64");

btVector3 ToBt(const Eigen::Vector3d& v) { return btVector3(v.x(), v.y(), v.z()); }
btQuaternion ToBt(const Eigen::Quaterniond& q) { return btQuaternion(q.x(), q.y(), q.z(), q.w()); }
Eigen::Vector3d FromBt(const btVector3& v) { return Eigen::Vector3d(v.x(), v.y(), v.z()); }
Eigen::Quaterniond FromBt(const btQuaternion& q) {
  return Eigen::Quaterniond(q.w(), q.x(), q.y(), q.z());
}

Pose Inverse(const Pose& p) {
  const Eigen::Quaterniond r = p.orientation.conjugate();
  return {-(r * p.position), r};
}

/// Bullet wants the link frame at the COM with a diagonal inertia. Returns that frame in the
/// spec body frame (translation = COM, rotation = principal axes, identity when the spec
/// inertia is already diagonal) and the principal moments (kg*m^2).
Pose PrincipalComFrame(const BodySpec& body, Eigen::Vector3d* principal) {
  Pose frame;
  frame.position = body.com;
  const Eigen::Matrix3d& inertia = body.inertia;
  const bool diagonal = inertia(0, 1) == 0 && inertia(0, 2) == 0 && inertia(1, 2) == 0 &&
                        inertia(1, 0) == 0 && inertia(2, 0) == 0 && inertia(2, 1) == 0;
  if (diagonal) {
    *principal = inertia.diagonal();
    return frame;
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(inertia);
  Eigen::Matrix3d axes = es.eigenvectors();
  if (axes.determinant() < 0) axes.col(2) = -axes.col(2);
  *principal = es.eigenvalues();
  frame.orientation = Eigen::Quaterniond(axes).normalized();
  return frame;
}

/// A hinge closure is two point constraints, at the hinge point and this far along the axis
/// (m): both pairs coincide iff the points coincide and the axes are parallel.
constexpr double kHingeLever = 0.1;

/// btMultiBodyDynamicsWorld solves a multibody constraint only inside a simulation island, and
/// islands are built from collision objects. This plant has none (no contacts), so every
/// closure has island id -1, and Bullet 3.24 would skip it without a word (its island -1 path
/// passes the typed-constraint count as the multibody-constraint count). This world hands the
/// constraints without an island to the solver batch that solveInternalConstraints runs. The
/// batch's arrays keep their capacity: after the warm-up step nothing here allocates.
class ClosedChainWorld final : public btMultiBodyDynamicsWorld {
 public:
  using btMultiBodyDynamicsWorld::btMultiBodyDynamicsWorld;
  void solveInternalConstraints(btContactSolverInfo& solver_info) override {
    for (int i = 0; i < m_sortedMultiBodyConstraints.size(); ++i) {
      btMultiBodyConstraint* constraint = m_sortedMultiBodyConstraints[i];
      if (btGetMultiBodyConstraintIslandId(constraint) < 0) {
        m_solverMultiBodyIslandCallback->m_multiBodyConstraints.push_back(constraint);
      }
    }
    btMultiBodyDynamicsWorld::solveInternalConstraints(solver_info);
  }
};

class BulletPlant final : public Plant {
 public:
  BulletPlant(const ModelSpec& spec, const BulletOptions& options, double step);
  ~BulletPlant() override;

  std::string Describe() const override { return description_; }
  int num_q() const override { return n_; }
  double step() const override { return h_; }
  void SetState(const Eigen::Ref<const Eigen::VectorXd>& q,
                const Eigen::Ref<const Eigen::VectorXd>& v) override;
  void Step(const Eigen::Ref<const Eigen::VectorXd>& tau) override;
  void GetState(Eigen::Ref<Eigen::VectorXd> q, Eigen::Ref<Eigen::VectorXd> v) const override;
  void GetBodyPoses(std::vector<Pose>* poses) const override;

 private:
  int n_ = 0;
  double h_ = 0;
  std::string description_;
  std::vector<int> parent_;         // Parent body index per body, -1 = world.
  std::vector<Pose> link_in_body_;  // Bullet link frame (COM, principal axes) in the body frame.
  std::vector<Pose> body_in_link_;  // Its inverse.
  // Bullet objects; destroyed in reverse order (the multibody first, the configuration last).
  std::unique_ptr<btDefaultCollisionConfiguration> collision_configuration_;
  std::unique_ptr<btCollisionDispatcher> dispatcher_;
  std::unique_ptr<btDbvtBroadphase> broadphase_;
  std::unique_ptr<btMultiBodyConstraintSolver> solver_;
  std::unique_ptr<ClosedChainWorld> world_;
  std::unique_ptr<btMultiBody> multibody_;
  // Loop closures (removed from the world before it goes).
  std::vector<std::unique_ptr<btMultiBodyPoint2Point>> closures_;
};

BulletPlant::BulletPlant(const ModelSpec& spec, const BulletOptions& options, double step)
    : n_(spec.num_joints()), h_(step) {
  parent_.resize(n_);
  link_in_body_.resize(n_);
  body_in_link_.resize(n_);
  std::vector<Eigen::Vector3d> principal(n_);
  for (int i = 0; i < n_; ++i) {
    parent_[i] = spec.joints[i].parent;
    link_in_body_[i] = PrincipalComFrame(spec.bodies[i], &principal[i]);
    body_in_link_[i] = Inverse(link_in_body_[i]);
  }

  collision_configuration_ = std::make_unique<btDefaultCollisionConfiguration>();
  dispatcher_ = std::make_unique<btCollisionDispatcher>(collision_configuration_.get());
  broadphase_ = std::make_unique<btDbvtBroadphase>();
  solver_ = std::make_unique<btMultiBodyConstraintSolver>();
  world_ = std::make_unique<ClosedChainWorld>(dispatcher_.get(), broadphase_.get(),
                                              solver_.get(), collision_configuration_.get());
  // Bullet's default gravity is (0, -10, 0).
  world_->setGravity(ToBt(spec.gravity));
  // The constraint solver: it only has closure rows (no contacts). Every setting that reaches a
  // multibody constraint row, explicit.
  btContactSolverInfo& solver_info = world_->getSolverInfo();
  solver_info.m_numIterations = options.solver_iterations;  // Sequential-impulse sweeps.
  solver_info.m_numNonContactInnerIterations = 1;           // Bullet's default: one per sweep.
  solver_info.m_leastSquaresResidualThreshold = 0;          // Every sweep runs.
  // Baumgarte factor of the closure rows: each step asks the constraint for the velocity that
  // removes this fraction of the gap in one step (Bullet's default 0.2, set explicitly).
  solver_info.m_erp = options.closure_erp;
  solver_info.m_globalCfm = 0;                              // No softness (rows use CFM 0).
  // Bullet's default mode: no SOLVER_USE_ARTICULATED_WARMSTARTING, so each step's closure
  // impulses start from zero and nothing of the warm-up step (or of a SetState) carries over.
  solver_info.m_solverMode = SOLVER_USE_WARMSTARTING | SOLVER_SIMD;

  // Fixed base at the world origin (its frame is the world frame); mass 0, it never moves.
  // canSleep = false: Bullet otherwise freezes slow bodies after 2 s.
  multibody_ = std::make_unique<btMultiBody>(n_, 0.0, btVector3(0, 0, 0), /*fixedBase=*/true,
                                             /*canSleep=*/false);
  multibody_->setBaseWorldTransform(btTransform::getIdentity());

  for (int i = 0; i < n_; ++i) {
    const JointSpec& joint = spec.joints[i];
    const Pose& link = link_in_body_[i];
    const Pose parent_link = joint.parent < 0 ? Pose{} : link_in_body_[joint.parent];
    const Eigen::Quaterniond parent_rot_inv = parent_link.orientation.conjugate();
    // The joint frame at q = 0 in the parent link frame: the pivot is its origin.
    // parentComToThisPivotOffset: parent COM -> pivot, in the parent link frame.
    const Eigen::Vector3d parent_com_to_pivot =
        parent_rot_inv * (joint.origin.position - parent_link.position);
    // This link frame in the parent link frame at q = 0, as a rotation (this -> parent).
    const Eigen::Quaterniond this_to_parent =
        (parent_rot_inv * joint.origin.orientation * link.orientation).normalized();
    // thisPivotToThisComOffset: pivot -> this COM, in this link frame. The pivot is the body
    // frame origin (the joint frame moved by q), the COM is at `com` in the body frame.
    const Eigen::Quaterniond link_rot_inv = link.orientation.conjugate();
    const Eigen::Vector3d pivot_to_com = link_rot_inv * link.position;
    // The joint axis in this link frame (the axis is the same in the joint and body frames).
    const Eigen::Vector3d axis = link_rot_inv * joint.axis;
    const btQuaternion rot_parent_to_this = ToBt(this_to_parent.conjugate());
    switch (joint.type) {
      case JointType::kRevolute:
        multibody_->setupRevolute(i, spec.bodies[i].mass, ToBt(principal[i]), joint.parent,
                                  rot_parent_to_this, ToBt(axis), ToBt(parent_com_to_pivot),
                                  ToBt(pivot_to_com), /*disableParentCollision=*/true);
        break;
      case JointType::kPrismatic:
        multibody_->setupPrismatic(i, spec.bodies[i].mass, ToBt(principal[i]), joint.parent,
                                   rot_parent_to_this, ToBt(axis), ToBt(parent_com_to_pivot),
                                   ToBt(pivot_to_com), /*disableParentCollision=*/true);
        break;
      default:
        throw ConfigError(fmt::format(
            "model '{}': joint '{}': the Bullet backend supports revolute and prismatic joints "
            "only",
            spec.name, joint.name));
    }
  }
  multibody_->finalizeMultiDof();

  // Defaults that corrupt a control experiment (models/bullet/README.md), all set explicitly.
  multibody_->setLinearDamping(0);   // Bullet default 0.04.
  multibody_->setAngularDamping(0);  // Bullet default 0.04.
  multibody_->setCanSleep(false);
  multibody_->setMaxCoordinateVelocity(options.max_coordinate_velocity);  // Default 100 rad/s.
  multibody_->setMaxAppliedImpulse(options.max_applied_impulse);          // Default 1000.
  multibody_->useGlobalVelocities(false);
  multibody_->useRK4Integration(false);  // Bullet's RK4 path is experimental; Euler is tested.
  multibody_->setUseGyroTerm(true);      // Keep the omega x I omega term (rigid-body physics).
  multibody_->setHasSelfCollision(false);
  multibody_->setBaseVel(btVector3(0, 0, 0));
  multibody_->setBaseOmega(btVector3(0, 0, 0));
  // No collision shapes: no colliders are created, and the filter group/mask 0 guarantees
  // nothing would collide even if one were added later.
  world_->addMultiBody(multibody_.get(), /*group=*/0, /*mask=*/0);

  const int version = btGetVersion();
  description_ =
      fmt::format("Bullet {}.{:02d} btMultiBody Featherstone ({}), semi-implicit Euler, h = {:g} s",
                  version / 100, version % 100, sizeof(btScalar) == 8 ? "float64" : "float32", h_);

  // Loop closures: point-to-point constraints between two links of this multibody (link -1,
  // the fixed base, is the world frame). Bullet takes the pivots in the link (COM, principal)
  // frames, so the spec's body-frame points are converted; the pivots are exact whatever the
  // configuration.
  auto pivot = [&](int body, const Eigen::Vector3d& point) {
    return ToBt(body < 0 ? point : body_in_link_[body].Apply(point));
  };
  auto add_point = [&](const ClosureSpec& c, const Eigen::Vector3d& point_a,
                       const Eigen::Vector3d& point_b) {
    closures_.push_back(std::make_unique<btMultiBodyPoint2Point>(
        multibody_.get(), c.body_a, multibody_.get(), c.body_b, pivot(c.body_a, point_a),
        pivot(c.body_b, point_b)));
    closures_.back()->setMaxAppliedImpulse(options.max_applied_impulse);  // Default 100 N*s.
    world_->addMultiBodyConstraint(closures_.back().get());
  };
  std::string closures;
  for (const ClosureSpec& c : spec.closures) {
    add_point(c, c.point_a, c.point_b);
    if (c.type == ClosureType::kHinge) {
      add_point(c, c.point_a + kHingeLever * c.axis_a, c.point_b + kHingeLever * c.axis_b);
    }
    closures += fmt::format("{}'{}' {}", closures.empty() ? "" : ", ", c.name,
                            c.type == ClosureType::kHinge
                                ? fmt::format("hinge = 2 btMultiBodyPoint2Point {:g} m apart",
                                              kHingeLever)
                                : std::string("btMultiBodyPoint2Point"));
  }
  if (!closures.empty()) {
    description_ += fmt::format(
        ", closures: {} (ERP = {:g}, max impulse {:g} N*s, {} solver iterations)", closures,
        options.closure_erp, options.max_applied_impulse, options.solver_iterations);
  }

  // One warm-up step, at the initial configuration where the closures are assembled, sizes
  // Bullet's internal scratch arrays so that Step never allocates; the state is then reset to
  // that configuration at rest.
  const Eigen::VectorXd q0 = InitialPositions(spec);
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(n_);
  SetState(q0, zero);
  Step(zero);
  SetState(q0, zero);
}

BulletPlant::~BulletPlant() {
  for (const auto& closure : closures_) world_->removeMultiBodyConstraint(closure.get());
  world_->removeMultiBody(multibody_.get());
}

void BulletPlant::SetState(const Eigen::Ref<const Eigen::VectorXd>& q,
                           const Eigen::Ref<const Eigen::VectorXd>& v) {
  for (int i = 0; i < n_; ++i) {
    multibody_->setJointPos(i, q[i]);  // Also refreshes the link's cached parent transform.
    multibody_->setJointVel(i, v[i]);
  }
  multibody_->setBaseVel(btVector3(0, 0, 0));
  multibody_->setBaseOmega(btVector3(0, 0, 0));
  multibody_->clearForcesAndTorques();
}

void BulletPlant::Step(const Eigen::Ref<const Eigen::VectorXd>& tau) {
  // addJointTorque is the generalized force of the joint: N*m (revolute) or N (prismatic).
  // Bullet clears it after the step.
  for (int i = 0; i < n_; ++i) multibody_->addJointTorque(i, tau[i]);
  // maxSubSteps = 0: exactly one step of h, no 60 Hz substepping or interpolation.
  world_->stepSimulation(h_, 0, h_);
}

void BulletPlant::GetState(Eigen::Ref<Eigen::VectorXd> q, Eigen::Ref<Eigen::VectorXd> v) const {
  for (int i = 0; i < n_; ++i) {
    q[i] = multibody_->getJointPos(i);  // Accumulated: multi-turn, no wrapping.
    v[i] = multibody_->getJointVel(i);
  }
}

void BulletPlant::GetBodyPoses(std::vector<Pose>* poses) const {
  if (static_cast<int>(poses->size()) != n_) poses->resize(n_);
  for (int i = 0; i < n_; ++i) {
    const int p = parent_[i];
    // World pose of the parent link frame (the base frame is the world frame).
    const Pose parent_link = p < 0 ? Pose{} : (*poses)[p] * link_in_body_[p];
    // Bullet caches, per link, the rotation parent -> this and the vector parent COM -> this
    // COM in this frame, both at the current q.
    const Eigen::Quaterniond this_to_parent =
        FromBt(multibody_->getParentToLocalRot(i)).conjugate().normalized();
    const Eigen::Vector3d com_offset = this_to_parent * FromBt(multibody_->getRVector(i));
    const Pose link{parent_link.Apply(com_offset),
                    (parent_link.orientation * this_to_parent).normalized()};
    (*poses)[i] = link * body_in_link_[i];
  }
}

}  // namespace

std::unique_ptr<Plant> MakeBulletPlant(const ModelSpec& spec, const BulletOptions& options,
                                       double step) {
  spec.Validate();
  if (spec.bodies.empty()) {
    throw ConfigError(
        fmt::format("model '{}': the Bullet backend needs at least one body", spec.name));
  }
  if (!(step > 0) || !std::isfinite(step)) {
    throw ConfigError(
        fmt::format("model '{}': physics step must be > 0 s, got {:g}", spec.name, step));
  }
  if (!(options.max_coordinate_velocity > 0) || !(options.max_applied_impulse > 0) ||
      options.solver_iterations < 1 || !(options.closure_erp >= 0 && options.closure_erp <= 1)) {
    throw ConfigError(fmt::format(
        "Bullet options: max_coordinate_velocity ({:g} rad/s) and max_applied_impulse ({:g} "
        "N*s) must be > 0, solver_iterations ({}) >= 1 and closure_erp ({:g}) in [0, 1]",
        options.max_coordinate_velocity, options.max_applied_impulse, options.solver_iterations,
        options.closure_erp));
  }
  RequireAssembledClosures(spec, "Bullet");
  // Joint armature: folded exactly into the body inertias, or refused (models/engines.h).
  return std::make_unique<BulletPlant>(ArmatureFoldedSpec(spec, "bullet"), options, step);
}

}  // namespace lb
