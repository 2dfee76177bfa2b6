#include "models/forces.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <fmt/format.h>

#include "bench/core/error.h"
#include "models/kinematics.h"

namespace lb {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

/// Calls fn(channel, unit) for each disturbance channel `element` reads, in order.
template <class F>
void ForEachDisturbance(const ModelSpec& spec, const ForceElement& element, F&& fn) {
  if (const auto* d = std::get_if<DrivenSpring>(&element)) {
    fn(d->disturbance, PositionUnit(spec.joints[d->joint].type));
  } else if (const auto* e = std::get_if<JointEffortInput>(&element)) {
    fn(e->disturbance, EffortUnit(spec.joints[e->joint].type));
  } else if (const auto* p = std::get_if<EndpointForce>(&element)) {
    for (const std::string& c : p->channels) fn(c, "N");
  } else if (const auto* c = std::get_if<PointCoupling>(&element)) {
    fn(c->disturbance, "m");
  } else if (const auto* hand = std::get_if<HandModel>(&element)) {
    if (!hand->target_disturbance.empty()) fn(hand->target_disturbance, "m");
  }
}

}  // namespace

double DrivenSpringEffort(const DrivenSpring& spring, double q, double v, double w,
                          double w_rate) {
  const double stretch = q - spring.rest - w;
  const double effort = -(spring.stiffness * stretch + spring.damping * (v - w_rate));
  if (!spring.unilateral) return effort;
  // A unilateral spring (a tyre) pushes but never pulls: nothing while stretched (out of
  // contact), and its damper cannot turn the push into a pull while it is compressed.
  return stretch > 0 ? 0.0 : std::max(effort, 0.0);
}

double TravelStopEffort(const JointTravelStop& stop, double q, double v) {
  if (q > stop.upper) {
    return std::min(0.0, -stop.stiffness * (q - stop.upper) - stop.damping * v);
  }
  if (q < stop.lower) {
    return std::max(0.0, -stop.stiffness * (q - stop.lower) - stop.damping * v);
  }
  return 0.0;
}

SignalLayout ForceDisturbanceLayout(const ModelSpec& spec) {
  SignalLayout layout;
  for (const ForceElement& f : spec.forces) {
    ForEachDisturbance(spec, f, [&](const std::string& channel, const char* unit) {
      if (layout.Find(channel) < 0) layout.Add({channel, unit, -kInf, kInf, "disturbance input"});
    });
  }
  return layout;
}

SignalLayout ForceTruthLayout(const ModelSpec& spec) {
  SignalLayout layout;
  for (const ForceElement& f : spec.forces) {
    const auto* c = std::get_if<PointCoupling>(&f);
    const auto* hand = std::get_if<HandModel>(&f);
    if ((c == nullptr || c->name.empty()) && hand == nullptr) continue;
    const std::string& name = c != nullptr ? c->name : hand->name;
    const std::string what = c != nullptr ? "point coupling " + name : "hand " + name;
    for (const char* axis : {"x", "y", "z"}) {
      layout.Add({"x/" + name + "/force_" + axis, "N", -kInf, kInf,
                  fmt::format("world {} force of the {} on its body point", axis, what)});
    }
    layout.Add({"x/" + name + "/power", "W", -kInf, kInf,
                fmt::format("power F . v_p the {} puts into the body at its point (> 0 = into "
                            "the device)",
                            what)});
    if (hand == nullptr) continue;
    for (const char* axis : {"x", "y", "z"}) {
      layout.Add({"x/" + name + "/" + axis, "m", -kInf, kInf,
                  fmt::format("world {} of the hand mass of {}", axis, name)});
    }
  }
  return layout;
}

ForceElements::ForceElements(const ModelSpec& spec, const SignalLayout& disturbances, double h)
    : h_(h) {
  spec_.name = spec.name;
  spec_.bodies = spec.bodies;
  spec_.joints = spec.joints;
  // Coulomb friction goes last: its stiction branch balances the sum of the other efforts.
  for (int pass = 0; pass < 2; ++pass) {
    for (const ForceElement& f : spec.forces) {
      if ((pass == 1) != std::holds_alternative<CoulombFriction>(f)) continue;
      Bound b;
      b.element = f;
      int k = 0;
      ForEachDisturbance(spec, f, [&](const std::string& channel, const char*) {
        b.w[k++] = disturbances.Require(channel, "force element input");
      });
      if (std::holds_alternative<LuGreFriction>(f)) {
        b.state = static_cast<int>(state_.size());
        state_.push_back(0.0);
      }
      if (const auto* hand = std::get_if<HandModel>(&f)) {
        // Semi-implicit Euler of the hand with the point held: stable iff
        // h^2 k / m + 2 h c / m < 4 (the Jury conditions of its 2x2 step matrix).
        const double stiffness = hand->contact_stiffness + hand->drive_stiffness;
        const double damping = hand->contact_damping + hand->drive_damping;
        const double bound = (h * h * stiffness + 2 * h * damping) / hand->mass;
        if (!(bound < 4)) {
          throw ConfigError(fmt::format(
              "model '{}': hand '{}': its integration is unstable at the physics step {:g} s: "
              "h^2 (k_c + k_d) / m_h + 2 h (c_c + c_d) / m_h = {:g} must be < 4 (a heavier "
              "hand, a softer or less damped pad, or a shorter step)",
              spec.name, hand->name, h, bound));
        }
        b.state = static_cast<int>(hands_.size());
        hands_.emplace_back();
      }
      elements_.push_back(std::move(b));
    }
  }
  poses_.resize(spec_.bodies.size());
}

void ForceElements::Reset() {
  std::fill(state_.begin(), state_.end(), 0.0);
  for (HandState& hand : hands_) hand = HandState{};
}

void ForceElements::PointMotion(const Eigen::VectorXd& q, const Eigen::VectorXd& v, int body,
                                const Eigen::Vector3d& point, Eigen::Vector3d* p,
                                Eigen::Vector3d* v_p) const {
  ForwardKinematicsInto(spec_, q, &poses_);
  *p = poses_[body].Apply(point);
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();
  for (int i = body; i >= 0; i = spec_.joints[i].parent) {
    const JointSpec& j = spec_.joints[i];
    const Pose parent = j.parent < 0 ? Pose{} : poses_[j.parent];
    const Pose frame = parent * j.origin;
    const Eigen::Vector3d axis = frame.orientation * j.axis;
    velocity += (j.type == JointType::kRevolute ? axis.cross(*p - frame.position) : axis) * v[i];
  }
  *v_p = velocity;
}

void ForceElements::AddPointForce(int body, const Eigen::Vector3d& p,
                                  const Eigen::Vector3d& force, Eigen::VectorXd* tau) const {
  for (int i = body; i >= 0; i = spec_.joints[i].parent) {
    const JointSpec& j = spec_.joints[i];
    const Pose parent = j.parent < 0 ? Pose{} : poses_[j.parent];
    const Pose frame = parent * j.origin;
    const Eigen::Vector3d axis = frame.orientation * j.axis;
    (*tau)[i] += j.type == JointType::kRevolute ? axis.cross(p - frame.position).dot(force)
                                                : axis.dot(force);
  }
}

Eigen::Vector3d ForceElements::HandTarget(const HandModel& hand, const Bound& b,
                                          const Eigen::Ref<const Eigen::VectorXd>& w) {
  return b.w[0] < 0 ? hand.target : Eigen::Vector3d(hand.target + hand.target_axis * w[b.w[0]]);
}

namespace {

/// The force of a point coupling on its body point p moving at v_p (world, N).
Eigen::Vector3d CouplingForce(const PointCoupling& c, const Eigen::Vector3d& p,
                              const Eigen::Vector3d& v_p, double w, double w_rate) {
  const Eigen::Vector3d p_u = c.anchor + c.axis * w;
  const Eigen::Vector3d v_u = c.axis * w_rate;
  return c.stiffness * (p_u - p) + c.damping * (v_u - v_p);
}

/// The force of a hand at (x_h, v_h) on its body point p moving at v_p (world, N).
Eigen::Vector3d HandForce(const HandModel& hand, const Eigen::Vector3d& x_h,
                          const Eigen::Vector3d& v_h, const Eigen::Vector3d& p,
                          const Eigen::Vector3d& v_p) {
  return hand.contact_stiffness * (x_h - p) + hand.contact_damping * (v_h - v_p);
}

}  // namespace

void ForceElements::Add(const Eigen::VectorXd& q, const Eigen::VectorXd& v,
                        const Eigen::Ref<const Eigen::VectorXd>& w,
                        const Eigen::Ref<const Eigen::VectorXd>& w_rate, Eigen::VectorXd* tau) {
  Eigen::VectorXd& t = *tau;
  const double h = h_;
  for (Bound& b : elements_) {
    std::visit(
        [&](const auto& e) {
          using T = std::decay_t<decltype(e)>;
          if constexpr (std::is_same_v<T, ViscousFriction>) {
            t[e.joint] -= e.damping * v[e.joint];
          } else if constexpr (std::is_same_v<T, JointSpringDamper>) {
            t[e.joint] -= e.stiffness * (q[e.joint] - e.rest) + e.damping * v[e.joint];
          } else if constexpr (std::is_same_v<T, JointCoupling>) {
            const double f = e.stiffness * (q[e.joint_a] - q[e.joint_b]) +
                             e.damping * (v[e.joint_a] - v[e.joint_b]);
            t[e.joint_a] -= f;
            t[e.joint_b] += f;
          } else if constexpr (std::is_same_v<T, DrivenSpring>) {
            t[e.joint] += DrivenSpringEffort(e, q[e.joint], v[e.joint], w[b.w[0]],
                                             w_rate[b.w[0]]);
          } else if constexpr (std::is_same_v<T, JointTravelStop>) {
            t[e.joint] += TravelStopEffort(e, q[e.joint], v[e.joint]);
          } else if constexpr (std::is_same_v<T, CoulombFriction>) {
            // Karnopp stick-slip: inside the stick band friction balances the other efforts
            // up to the breakaway level; outside it opposes the motion at the kinetic level.
            const double vj = v[e.joint];
            if (std::abs(vj) < e.stick_velocity) {
              const double breakaway = std::max(e.static_force, e.coulomb_force);
              t[e.joint] -= std::clamp(t[e.joint], -breakaway, breakaway);
            } else {
              t[e.joint] -= std::copysign(e.coulomb_force, vj);
            }
          } else if constexpr (std::is_same_v<T, LuGreFriction>) {
            // dz/dt = v - a z with a = sigma0 |v| / g(v) >= 0, v held over the step: exact.
            const double vj = v[e.joint];
            const double ratio = vj / e.stribeck_velocity;
            const double g = e.coulomb_force +
                             (e.static_force - e.coulomb_force) * std::exp(-ratio * ratio);
            double& z = state_[b.state];
            const double z0 = z;
            const double a = g > 0 ? e.sigma0 * std::abs(vj) / g : 0.0;
            double z1, z_mean;  // end-of-step and step-average deflection, both exact
            if (a * h > 1e-12) {
              const double z_ss = vj / a;
              const double decay = std::exp(-a * h);
              z1 = z_ss + (z0 - z_ss) * decay;
              z_mean = z_ss + (z0 - z_ss) * (1 - decay) / (a * h);
            } else {
              z1 = z0 + vj * h;
              z_mean = z0 + 0.5 * vj * h;
            }
            const double dz = (z1 - z0) / h;
            z = z1;
            t[e.joint] -= e.sigma0 * z_mean + e.sigma1 * dz + e.sigma2 * vj;
          } else if constexpr (std::is_same_v<T, JointEffortInput>) {
            t[e.joint] += w[b.w[0]];  // N*m or N along +axis
          } else if constexpr (std::is_same_v<T, EndpointForce>) {
            // tau += J^T F for the point on the body, walking the chain to the root.
            ForwardKinematicsInto(spec_, q, &poses_);
            const Eigen::Vector3d p = poses_[e.body].Apply(e.point);
            const Eigen::Vector3d force(w[b.w[0]], w[b.w[1]], w[b.w[2]]);
            AddPointForce(e.body, p, force, tau);
          } else if constexpr (std::is_same_v<T, PointCoupling>) {
            Eigen::Vector3d p, v_p;
            PointMotion(q, v, e.body, e.point, &p, &v_p);
            AddPointForce(e.body, p, CouplingForce(e, p, v_p, w[b.w[0]], w_rate[b.w[0]]), tau);
          } else if constexpr (std::is_same_v<T, HandModel>) {
            Eigen::Vector3d p, v_p;
            PointMotion(q, v, e.body, e.point, &p, &v_p);
            HandState& hand = hands_[b.state];
            if (!hand.placed) {
              hand.position = p;
              hand.velocity.setZero();
              hand.placed = true;
            }
            const Eigen::Vector3d force = HandForce(e, hand.position, hand.velocity, p, v_p);
            const Eigen::Vector3d drive =
                e.drive_stiffness * (HandTarget(e, b, w) - hand.position) -
                e.drive_damping * hand.velocity;
            hand.velocity += h / e.mass * (drive - force);
            hand.position += h * hand.velocity;
            AddPointForce(e.body, p, force, tau);
          }
        },
        b.element);
  }
}

double ForceElements::PotentialEnergy(const Eigen::VectorXd& q,
                                      const Eigen::Ref<const Eigen::VectorXd>& w) const {
  double energy = 0;
  for (const Bound& b : elements_) {
    if (const auto* s = std::get_if<JointSpringDamper>(&b.element)) {
      const double x = q[s->joint] - s->rest;
      energy += 0.5 * s->stiffness * x * x;
    } else if (const auto* c = std::get_if<JointCoupling>(&b.element)) {
      const double x = q[c->joint_a] - q[c->joint_b];
      energy += 0.5 * c->stiffness * x * x;
    } else if (const auto* d = std::get_if<DrivenSpring>(&b.element)) {
      const double x = q[d->joint] - d->rest - w[b.w[0]];
      if (!(d->unilateral && x > 0)) energy += 0.5 * d->stiffness * x * x;
    } else if (const auto* stop = std::get_if<JointTravelStop>(&b.element)) {
      const double qj = q[stop->joint];
      const double x = qj > stop->upper ? qj - stop->upper
                       : qj < stop->lower ? qj - stop->lower
                                          : 0.0;
      energy += 0.5 * stop->stiffness * x * x;
    } else if (const auto* c = std::get_if<PointCoupling>(&b.element)) {
      ForwardKinematicsInto(spec_, q, &poses_);
      const Eigen::Vector3d p = poses_[c->body].Apply(c->point);
      energy += 0.5 * c->stiffness * (c->anchor + c->axis * w[b.w[0]] - p).squaredNorm();
    } else if (const auto* hand = std::get_if<HandModel>(&b.element)) {
      ForwardKinematicsInto(spec_, q, &poses_);
      const Eigen::Vector3d p = poses_[hand->body].Apply(hand->point);
      const HandState& s = hands_[b.state];
      const Eigen::Vector3d x_h = s.placed ? s.position : p;
      energy += 0.5 * hand->contact_stiffness * (x_h - p).squaredNorm() +
                0.5 * hand->drive_stiffness * (HandTarget(*hand, b, w) - x_h).squaredNorm();
    }
  }
  return energy;
}

double ForceElements::HandKineticEnergy() const {
  double energy = 0;
  for (const Bound& b : elements_) {
    if (const auto* hand = std::get_if<HandModel>(&b.element)) {
      const HandState& s = hands_[b.state];
      if (s.placed) energy += 0.5 * hand->mass * s.velocity.squaredNorm();
    }
  }
  return energy;
}

void ForceElements::Truth(const Eigen::VectorXd& q, const Eigen::VectorXd& v,
                          const Eigen::Ref<const Eigen::VectorXd>& w,
                          const Eigen::Ref<const Eigen::VectorXd>& w_rate,
                          Eigen::Ref<Eigen::VectorXd> x) const {
  // elements_ keeps the spec order but for Coulomb friction (moved last), which has no truth:
  // the order of ForceTruthLayout.
  Eigen::Index k = 0;
  auto put = [&](const Eigen::Vector3d& force, const Eigen::Vector3d& v_p) {
    x[k++] = force.x();
    x[k++] = force.y();
    x[k++] = force.z();
    x[k++] = force.dot(v_p);
  };
  for (const Bound& b : elements_) {
    if (const auto* c = std::get_if<PointCoupling>(&b.element)) {
      if (c->name.empty()) continue;
      Eigen::Vector3d p, v_p;
      PointMotion(q, v, c->body, c->point, &p, &v_p);
      put(CouplingForce(*c, p, v_p, w[b.w[0]], w_rate[b.w[0]]), v_p);
    } else if (const auto* hand = std::get_if<HandModel>(&b.element)) {
      Eigen::Vector3d p, v_p;
      PointMotion(q, v, hand->body, hand->point, &p, &v_p);
      const HandState& s = hands_[b.state];
      const Eigen::Vector3d x_h = s.placed ? s.position : p;
      const Eigen::Vector3d v_h = s.placed ? s.velocity : Eigen::Vector3d::Zero();
      put(HandForce(*hand, x_h, v_h, p, v_p), v_p);
      x[k++] = x_h.x();
      x[k++] = x_h.y();
      x[k++] = x_h.z();
    }
  }
}

}  // namespace lb
