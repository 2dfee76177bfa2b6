#include "models/quarter_car/quarter_car.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <cmath>
#include <numbers>

#include "bench/core/error.h"

namespace lb {
namespace {

constexpr double kGravity = 9.81;  // m/s^2, the spec's gravity (-z)

// Visual geometry (renderer only; m).
constexpr double kWheelRadius = 0.3;    // the wheel joint frame sits this high above the road
constexpr double kWheelWidth = 0.2;
constexpr double kBodyAboveWheel = 0.75;  // suspension joint frame above the wheel centre
const Eigen::Vector3d kBodyBox(0.8, 0.5, 0.25);

}  // namespace

template <class A>
void QuarterCarParams::Serialize(A* a) {
  a->VisitEnum("parameter_set", &parameter_set, QuarterCarParameterSets(),
               "the set the other keys start from: chapter (Senthilkumar 2012: 300 kg, 60 kg, "
               "16 850 N/m, 1000 N*s/m, 190 000 N/m) or lin_kanellakopoulos (Lin & "
               "Kanellakopoulos 1997: 290 kg, 59 kg, 16 812 N/m, 1000 N*s/m, 190 000 N/m); a key "
               "given beside it overrides the set's value");
  a->Visit("sprung_mass", &sprung_mass, "kg", "M_s, the sprung mass (a quarter of the body)",
           Positive());
  a->Visit("unsprung_mass", &unsprung_mass, "kg",
           "M_us, the unsprung mass (wheel, tyre, brake, axle share)", Positive());
  a->Visit("suspension_stiffness", &suspension_stiffness, "N/m", "K_s, suspension spring",
           Positive());
  a->Visit("suspension_damping", &suspension_damping, "N*s/m", "C_s, suspension damper",
           NonNegative());
  a->Visit("tyre_stiffness", &tyre_stiffness, "N/m", "K_t, tyre vertical stiffness", Positive());
  a->Visit("tyre_damping", &tyre_damping, "N*s/m",
           "C_t, tyre damping (not in the chapter nor its source: 0)", NonNegative());
  a->VisitEnum("tyre_contact", &tyre_contact, {"linear", "unilateral"},
               "linear: the tyre spring may pull the wheel to the road (the chapter's model); "
               "unilateral: it only pushes and the wheel leaves the road");
  a->Visit("travel_limit", &travel_limit, "m",
           "|z_s - z_us| at which the bump stop engages (the chapter's +-8 cm)", Positive());
  a->Visit("bump_stop", &bump_stop, "-",
           "true: a stiff stop beyond +-travel_limit pushes back (hits counted); false: none");
  a->Visit("bump_stop_stiffness", &bump_stop_stiffness, "N/m",
           "stiffness of the bump stop beyond the travel limit (chosen: 1e6 N/m, 60 x K_s)",
           Positive());
  a->Visit("bump_stop_damping", &bump_stop_damping, "N*s/m",
           "damping of the bump stop while on it (pushing only)", NonNegative());
  a->VisitEnum("actuator", &actuator, QuarterCarActuators(),
               "the actuator between wheel and body: none (passive), ideal_force (u/actuator/"
               "force, N) or hydraulic (the valve-cylinder, u/valve/input or, with "
               "force_loop_gain > 0, u/actuator/force)");
  a->Visit("force_limit", &force_limit, "N",
           "|F| of the ideal_force actuator (default A P_s of the valve, 3464.74 N)", Positive());
  a->Visit("piston_area", &piston_area, "m^2", "A, cylinder piston area", Positive());
  a->Visit("alpha", &alpha, "N/m^5", "alpha = 4 beta_e / V_t (bulk modulus over volume)",
           Positive());
  a->Visit("beta", &beta, "1/s", "beta = alpha C_tp, piston leakage", NonNegative());
  a->Visit("gamma", &gamma, "N/(m^2.5*kg^0.5)", "gamma = alpha C_d w / sqrt(rho), valve flow",
           Positive());
  a->Visit("supply_pressure", &supply_pressure, "Pa",
           "P_s, supply pressure (1500 psi = 10 342 500 Pa; the chapter prints 10.55 MPa)",
           Positive());
  a->Visit("spool_time_constant", &spool_time_constant, "s", "tau, spool valve time constant",
           Positive());
  a->Visit("valve_gain", &valve_gain, "m",
           "k_v, spool target per unit of u/valve/input (not in the chapter; 1e-3 m: full "
           "spool at |u| = 10, a +-10 V servo-valve drive)",
           Positive());
  a->Visit("spool_limit", &spool_limit, "m", "|x_v|, spool travel (the chapter's +-1 cm)",
           Positive());
  a->Visit("force_loop_gain", &force_loop_gain, "m/N",
           "> 0: an inner force loop, spool target force_loop_gain (F_des - A P_L), and the "
           "command is u/actuator/force; 0: the command is the valve drive u/valve/input",
           NonNegative());
  a->Visit("accelerometer_noise", &accelerometer_noise, "m/s^2",
           "standard deviation of white noise on y/body/acceleration", NonNegative());
  a->Visit("initial_body_displacement", &initial_body_displacement, "m",
           "z_s(0) from static equilibrium (free vibration)", AnyValue());
  a->Visit("initial_wheel_displacement", &initial_wheel_displacement, "m",
           "z_us(0) from static equilibrium (free vibration)", AnyValue());
  a->Visit("render_speed", &render_speed, "m/s",
           "speed the road ribbon scrolls at in the video (a bump or step road has no speed of "
           "its own)",
           Positive());
}

template void QuarterCarParams::Serialize<TomlReader>(TomlReader*);
template void QuarterCarParams::Serialize<TomlWriter>(TomlWriter*);
template void QuarterCarParams::Serialize<Describer>(Describer*);

void QuarterCarParams::Validate() const {
  if (!std::isfinite(initial_body_displacement)) {
    throw KeyError("initial_body_displacement",
                   fmt::format("initial_body_displacement must be finite (m), got {:g}",
                               initial_body_displacement));
  }
  if (!std::isfinite(initial_wheel_displacement)) {
    throw KeyError("initial_wheel_displacement",
                   fmt::format("initial_wheel_displacement must be finite (m), got {:g}",
                               initial_wheel_displacement));
  }
  if (force_loop_gain > 0 && actuator != "hydraulic") {
    throw KeyError("force_loop_gain",
                   fmt::format("force_loop_gain = {:g} m/N closes the force loop of the "
                               "hydraulic actuator, but actuator = \"{}\"; set actuator = "
                               "\"hydraulic\" or force_loop_gain = 0",
                               force_loop_gain, actuator));
  }
}

QuarterCarParams QuarterCarParameterSet(const std::string& name) {
  QuarterCarParams p;  // chapter
  if (name == "chapter") return p;
  if (name == "lin_kanellakopoulos") {
    p.parameter_set = name;
    p.sprung_mass = 290;
    p.unsprung_mass = 59;
    p.suspension_stiffness = 16812;
    p.suspension_damping = 1000;
    p.tyre_stiffness = 190000;
    return p;
  }
  throw ConfigError(fmt::format("unknown quarter_car parameter_set '{}'; the sets are: {}", name,
                                fmt::join(QuarterCarParameterSets(), ", ")));
}

double QuarterCarStaticTyreLoad(const QuarterCarParams& p) {
  return (p.sprung_mass + p.unsprung_mass) * kGravity;
}

double QuarterCarStaticTyreCompression(const QuarterCarParams& p) {
  return QuarterCarStaticTyreLoad(p) / p.tyre_stiffness;
}

ModelSpec BuildQuarterCarSpec(const QuarterCarParams& p) {
  ModelSpec s;
  s.name = "quarter_car";
  s.gravity = Eigen::Vector3d(0, 0, -kGravity);
  constexpr int kWheel = 0, kBody = 1;

  // Bodies: the wheel a disc about its axle (world y), the body a box.
  const double mw = p.unsprung_mass, r = kWheelRadius, w = kWheelWidth;
  const Eigen::Matrix3d wheel_inertia =
      Eigen::Vector3d(mw * (3 * r * r + w * w) / 12, mw * r * r / 2, mw * (3 * r * r + w * w) / 12)
          .asDiagonal();
  const double mb = p.sprung_mass;
  const Eigen::Vector3d& b = kBodyBox;
  const Eigen::Matrix3d body_inertia =
      Eigen::Vector3d(mb / 12 * (b.y() * b.y() + b.z() * b.z()),
                      mb / 12 * (b.x() * b.x() + b.z() * b.z()),
                      mb / 12 * (b.x() * b.x() + b.y() * b.y()))
          .asDiagonal();
  s.bodies.push_back({"wheel", mw, Eigen::Vector3d::Zero(), wheel_inertia});
  s.bodies.push_back({"body", mb, Eigen::Vector3d::Zero(), body_inertia});

  JointSpec wheel;
  wheel.name = "wheel";
  wheel.type = JointType::kPrismatic;
  wheel.parent = -1;
  wheel.origin.position = Eigen::Vector3d(0, 0, kWheelRadius);
  wheel.axis = Eigen::Vector3d::UnitZ();
  wheel.initial = p.initial_wheel_displacement;
  JointSpec suspension;
  suspension.name = "suspension";
  suspension.type = JointType::kPrismatic;
  suspension.parent = kWheel;
  suspension.origin.position = Eigen::Vector3d(0, 0, kBodyAboveWheel);
  suspension.axis = Eigen::Vector3d::UnitZ();
  suspension.initial = p.initial_body_displacement - p.initial_wheel_displacement;
  s.joints = {wheel, suspension};

  // Static equilibrium at q = 0: the suspension spring carries M_s g and the tyre
  // (M_s + M_us) g there (rest positions above q = 0 by the static sag M g / K).
  DrivenSpring tyre;
  tyre.joint = kWheel;
  tyre.disturbance = "w/road/height";
  tyre.stiffness = p.tyre_stiffness;
  tyre.damping = p.tyre_damping;
  tyre.rest = QuarterCarStaticTyreCompression(p);
  tyre.unilateral = p.tyre_contact == "unilateral";
  tyre.name = "tyre";
  s.forces.push_back(tyre);
  s.forces.push_back(JointSpringDamper{kBody, p.suspension_stiffness, p.suspension_damping,
                                       p.sprung_mass * kGravity / p.suspension_stiffness});
  if (p.bump_stop) {
    s.forces.push_back(JointTravelStop{kBody, -p.travel_limit, p.travel_limit,
                                       p.bump_stop_stiffness, p.bump_stop_damping});
  }

  // The actuator between wheel and body (joint 1): its effort pushes the body up and the
  // wheel down.
  if (p.actuator == "ideal_force") {
    ActuatorSpec a;
    a.joint = kBody;
    a.command = "u/actuator/force";
    a.effort_limit = p.force_limit;
    a.type = EffortSource{};
    s.actuators.push_back(a);
  } else if (p.actuator == "hydraulic") {
    ActuatorSpec a;
    a.joint = kBody;
    a.command = p.force_loop_gain > 0 ? "u/actuator/force" : "u/valve/input";
    HydraulicValve v;
    v.piston_area = p.piston_area;
    v.alpha = p.alpha;
    v.beta = p.beta;
    v.gamma = p.gamma;
    v.supply_pressure = p.supply_pressure;
    v.spool_time_constant = p.spool_time_constant;
    v.valve_gain = p.valve_gain;
    v.spool_limit = p.spool_limit;
    v.force_loop_gain = p.force_loop_gain;
    a.type = v;
    s.actuators.push_back(a);
  }

  // Sensors (measurements y/, and the derived sensors' noise-free truth x/).
  const Eigen::Vector3d up = Eigen::Vector3d::UnitZ(), origin = Eigen::Vector3d::Zero();
  AccelerometerSpec accelerometer;
  accelerometer.channel = "y/body/acceleration";
  accelerometer.body = kBody;
  accelerometer.point = origin;
  accelerometer.axis = up;
  accelerometer.noise_std = p.accelerometer_noise;
  accelerometer.truth = "x/body/acceleration";
  // Order = the rendered panel's order: body acceleration, travel and tyre deflection first.
  s.sensors.push_back(accelerometer);
  s.sensors.push_back(
      JointSensorSpec{"y/suspension/position", kBody, SensorQuantity::kPosition, 0, 1, 0});
  s.sensors.push_back(
      DeflectionSensorSpec{"y/tyre/deflection", "x/tyre/deflection", kWheel, "w/road/height", 0});
  s.sensors.push_back(PointVelocitySpec{"y/body/velocity", "x/body/velocity", kBody, origin, up, 0});
  s.sensors.push_back(
      JointSensorSpec{"y/wheel/velocity", kWheel, SensorQuantity::kRate, 0, 1, 0});
  if (p.actuator != "none") {
    s.sensors.push_back(ActuatorTruthSensorSpec{"y/actuator/force", "x/suspension/effort", 0});
  }
  if (p.actuator == "hydraulic") {
    s.sensors.push_back(ActuatorTruthSensorSpec{"y/valve/spool", "x/suspension/spool", 0});
  }
  s.sensors.push_back(PointDisplacementSpec{"", "x/body/position", kBody, origin, up, 0});

  // Visuals: the wheel (a cylinder about y) with a hub bracket on top, the body box; the
  // spring, damper and actuator between bracket and body; the road under the tyre.
  const Eigen::Vector4d kTyre(0.12, 0.12, 0.13, 1), kHub(0.7, 0.7, 0.72, 1),
      kBodyColour(0.15, 0.45, 0.80, 1), kSpring(0.85, 0.45, 0.10, 1),
      kDamper(0.55, 0.57, 0.6, 1), kActuator(0.8, 0.15, 0.15, 1);
  VisualSpec tyre_visual =
      MakeVisual(kWheel, Shape::kCylinder, {r, r, w}, Eigen::Vector3d::Zero(), kTyre);
  tyre_visual.pose.orientation =
      Eigen::Quaterniond(Eigen::AngleAxisd(std::numbers::pi / 2, Eigen::Vector3d::UnitX()));
  VisualSpec hub_visual =
      MakeVisual(kWheel, Shape::kCylinder, {0.12, 0.12, w + 0.02}, Eigen::Vector3d::Zero(), kHub);
  hub_visual.pose.orientation = tyre_visual.pose.orientation;
  const double bracket_z = r + 0.05;  // above the tyre
  s.visuals = {
      tyre_visual,
      hub_visual,
      MakeVisual(kWheel, Shape::kBox, {0.06, 0.06, bracket_z}, {0, -w / 2 - 0.05, bracket_z / 2},
                 kHub),
      MakeVisual(kWheel, Shape::kBox, {0.5, 0.1, 0.04}, {0, 0, bracket_z}, kHub),
      MakeVisual(kBody, Shape::kBox, kBodyBox, Eigen::Vector3d::Zero(), kBodyColour),
  };
  const double link_bottom = bracket_z + 0.02;        // in the wheel frame
  const double link_top = -kBodyBox.z() / 2;          // in the body frame
  auto link = [&](double x, LinkShape shape, double radius, const Eigen::Vector4d& rgba) {
    LinkVisualSpec l;
    l.body_a = kWheel;
    l.point_a = Eigen::Vector3d(x, 0, link_bottom);
    l.body_b = kBody;
    l.point_b = Eigen::Vector3d(x, 0, link_top);
    l.shape = shape;
    l.radius = radius;
    l.turns = 7;
    l.rgba = rgba;
    return l;
  };
  s.links.push_back(link(-0.15, LinkShape::kSpring, 0.05, kSpring));
  s.links.push_back(link(0.0, LinkShape::kDamper, 0.025, kDamper));
  if (p.actuator != "none") s.links.push_back(link(0.15, LinkShape::kRod, 0.02, kActuator));
  RoadVisualSpec road;
  road.disturbance = "w/road/height";
  road.speed = p.render_speed;
  road.contact = Eigen::Vector3d::Zero();  // the tyre's bottom at equilibrium, z_r = 0
  road.width = w + 0.1;
  s.roads.push_back(road);
  return s;
}

namespace {

std::vector<ModelMetric> QuarterCarMetrics(const QuarterCarParams& p) {
  const double load = QuarterCarStaticTyreLoad(p);
  auto metric = [](std::string name, std::string kind, std::string channel, std::string unit,
                   std::string description) {
    ModelMetric m;
    m.name = std::move(name);
    m.kind = std::move(kind);
    m.channel = std::move(channel);
    m.unit = std::move(unit);
    m.description = std::move(description);
    return m;
  };
  std::vector<ModelMetric> out;
  out.push_back(metric("body.peak_acceleration", "peak_abs", "x/body/acceleration", "m/s^2",
                       "max |body acceleration| (kinematic, gravity not included)"));
  out.push_back(metric("body.rms_acceleration", "rms", "x/body/acceleration", "m/s^2",
                       "RMS body acceleration over the run"));
  out.push_back(metric("body.wk_rms_acceleration", "wk_rms", "x/body/acceleration", "m/s^2",
                       "RMS of the ISO 2631-1 W_k frequency-weighted body acceleration"));
  ModelMetric settling =
      metric("body.settling_time", "settling", "x/suspension/position", "s",
             "time (from t = 0) after which the body stays within 1 mm of its rest on the "
             "wheel, |z_s - z_us| <= 1 mm, and stays there for at least 1 s to the end of the "
             "run (the travel, not z_s: after a step road the body rests at the new road "
             "level)");
  settling.threshold = 1e-3;
  // Undefined unless the record then stays in the band for a second (more than the 0.87 s body
  // period): a run that ends mid-oscillation may pass through the band on its last samples.
  settling.hold = 1.0;
  out.push_back(settling);
  out.push_back(metric("suspension.peak_travel", "peak_abs", "x/suspension/position", "m",
                       "max |z_s - z_us|"));
  out.push_back(metric("suspension.max_extension", "max", "x/suspension/position", "m",
                       "max (z_s - z_us): extension"));
  ModelMetric compression = metric("suspension.max_compression", "max", "x/suspension/position",
                                   "m", "max (z_us - z_s): compression, as a positive number");
  compression.scale = -1;
  out.push_back(compression);
  ModelMetric hits = metric("suspension.bump_stop_hits", "hits_abs", "x/suspension/position", "-",
                            "times |z_s - z_us| reaches the travel limit (the bump stop)");
  hits.threshold = p.travel_limit;
  out.push_back(hits);
  out.push_back(metric("tyre.rebound_peak", "max", "x/tyre/deflection", "m",
                       "max (z_us - z_r): the wheel's rebound above the road (the chapter's "
                       "'tyre deflection' column)"));
  out.push_back(metric("tyre.peak_deflection", "peak_abs", "x/tyre/deflection", "m",
                       "max |z_us - z_r|"));
  ModelMetric lift = metric("tyre.lift_off_time", "time_below", "x/tyre/load", "s",
                            "total time the tyre carries no load (x/tyre/load below 1e-6 N; "
                            "a linear tyre: the time it would pull)");
  lift.threshold = 1e-6;
  out.push_back(lift);
  ModelMetric load_ratio =
      metric("tyre.rms_dynamic_load_ratio", "rms", "x/tyre/load", "-",
             "RMS of the dynamic tyre load over the static load (M_s + M_us) g: road holding");
  load_ratio.offset = load;
  load_ratio.scale = 1 / load;
  out.push_back(load_ratio);
  if (p.actuator != "none") {
    out.push_back(metric("actuator.peak_force", "peak_abs", "x/suspension/effort", "N",
                         "max |actuator force|"));
    out.push_back(metric("actuator.rms_force", "rms", "x/suspension/effort", "N",
                         "RMS actuator force"));
    ModelMetric power = metric("actuator.mean_power", "mean_abs_product", "x/suspension/effort",
                               "W", "time mean of |F (z_s' - z_us')|, the mechanical power the "
                                    "actuator exchanges");
    power.channel2 = "x/suspension/velocity";
    out.push_back(power);
  }
  if (p.actuator == "hydraulic") {
    ModelMetric supply = metric("actuator.mean_supply_power", "mean_abs", "x/suspension/flow",
                                "W", "time mean of P_s |Q_L|, the hydraulic power the valve "
                                     "draws from the supply (a four-way valve passes |Q_L|)");
    supply.scale = p.supply_pressure;
    out.push_back(supply);
  }
  return out;
}

/// Reads parameter_set first, starts from that set, then reads every key given (strictly).
toml::table ExpandQuarterCar(const toml::table* params, const std::string& path,
                            const std::string& file) {
  return ExpandParamsFromSet<QuarterCarParams>(params, path, file, QuarterCarParameterSets(), QuarterCarParameterSet);
}

}  // namespace

ModelEntry QuarterCarModelEntry() {
  ModelEntry e;
  e.name = "quarter_car";
  e.summary =
      "quarter-car active suspension of Senthilkumar (2012) (wheel and body on prismatic "
      "joints, tyre on the road, bump stop, hydraulic valve-cylinder of Lin & Kanellakopoulos "
      "1997)";
  e.describe = [] { return Describer::Describe(QuarterCarParams{}); };
  e.expand = ExpandQuarterCar;
  e.spec = [](const toml::table& t) {
    return BuildQuarterCarSpec(ParamsFromTable<QuarterCarParams>(t));
  };
  e.reference = [](const toml::table& t, const ModelSpec& spec,
                   double h) -> std::unique_ptr<Dynamics> {
    return MakeQuarterCarReference(ParamsFromTable<QuarterCarParams>(t), spec, h);
  };
  // Dampers, the bump stop (it is damped, and the energy check starts beyond the travel
  // limit) and the actuator (an energy source) off; the linear tyre (a unilateral one
  // lifts off, which is conservative but not smooth).
  e.conservative = {"actuator = \"none\"", "suspension_damping = 0.0", "tyre_damping = 0.0",
                    "bump_stop = false", "tyre_contact = \"linear\""};
  e.metrics = [](const toml::table& t) {
    return QuarterCarMetrics(ParamsFromTable<QuarterCarParams>(t));
  };
  return e;
}

}  // namespace lb
