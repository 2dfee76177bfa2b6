// The default signal groups of the plots and the trace panel on the channel sets of the
// shipped scenarios (renders/README.md, "Signal groups"): a group per measured quantity
// (y/E/Q with x/E/Q and its reference), then the commands, each with the reference it is the
// open-loop output of; never a command source as a group of its own.

#include <fmt/format.h>

#include <catch2/catch.hpp>
#include <algorithm>
#include <filesystem>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "bench/core/signal.h"
#include "bench/run/runner.h"
#include "bench/scenario/scenario.h"
#include "renders/signal_groups.h"

namespace lb {
namespace {

namespace fs = std::filesystem;

std::string ShippedScenario(const std::string& name) {
  return std::string(LB_SOURCE_DIR) + "/bench/scenarios/" + name + ".toml";
}

// The channels a shipped scenario records on its reference realisation, with their units,
// as a two-row recording (the groups depend on the channels alone).
Recording ChannelsOf(const std::string& path) {
  const Scenario s = LoadScenario(path);
  const RunSetup setup = BuildRun(s, "reference");
  Recording rec;
  rec.channels = setup.recorded;
  rec.time = {0.0, 1.0};
  rec.columns.assign(rec.channels.size(), std::vector<double>{0.0, 1.0});
  return rec;
}

std::vector<std::string> Ids(const std::vector<SignalGroup>& groups) {
  std::vector<std::string> out;
  for (const SignalGroup& g : groups) out.push_back(g.id);
  return out;
}

// "name:role" per trace, e.g. "y/load/angle:measured".
std::vector<std::string> Traces(const Recording& rec, const SignalGroup& g) {
  std::vector<std::string> out;
  for (const GroupTrace& t : g.traces) {
    const char* role = t.role == TraceRole::kReference  ? "reference"
                       : t.role == TraceRole::kMeasured ? "measured"
                       : t.role == TraceRole::kTrue     ? "true"
                       : t.role == TraceRole::kCommand  ? "command"
                       : t.role == TraceRole::kError    ? "error"
                                                        : "other";
    out.push_back(rec.channels[t.column].name + ":" + role);
  }
  return out;
}

std::vector<std::string> Labels(const SignalGroup& g) {
  std::vector<std::string> out;
  for (const GroupTrace& t : g.traces) out.push_back(t.label);
  return out;
}

using Strings = std::vector<std::string>;

TEST_CASE("Signal groups of the closed-loop SCARA: tracked angles, rates, torques",
          "[renders][signals]") {
  const Recording rec = ChannelsOf(ShippedScenario("scara_tdc_step"));
  const std::vector<SignalGroup> plots = PlotGroups(rec);
  CHECK(Ids(plots) == Strings{"joint1_angle", "joint2_angle", "joint1_rate", "joint2_rate",
                              "commands", "errors", "joint1_effort", "joint2_effort", "tool"});
  REQUIRE(plots.size() == 9);
  CHECK(Traces(rec, plots[0]) == Strings{"r/joint1/angle:reference", "y/joint1/angle:measured",
                                         "x/joint1/angle:true"});
  CHECK(plots[0].AxisLabel() == "joint1 angle (rad)");
  CHECK(Traces(rec, plots[2]) == Strings{"y/joint1/rate:measured", "x/joint1/rate:true"});
  CHECK(plots[2].AxisLabel() == "joint1 rate (rad/s)");
  CHECK(Traces(rec, plots[4]) == Strings{"u/joint1/torque:command", "u/joint2/torque:command"});
  CHECK(plots[4].AxisLabel() == "commands (N*m)");
  CHECK(Traces(rec, plots[8]) == Strings{"x/tool/x:true", "x/tool/y:true", "x/tool/z:true"});

  const std::vector<SignalGroup> overlay = OverlayGroups(rec, {}, {});
  CHECK(Ids(overlay) == Strings{"joint1_angle", "joint2_angle", "joint1_rate", "commands"});
  REQUIRE(overlay.size() == 4);
  CHECK(Labels(overlay[0]) == Strings{"reference", "measured", "true"});
  CHECK(overlay[3].title == "torque commands");
  CHECK(Labels(overlay[3]) == Strings{"joint1", "joint2"});
}

TEST_CASE("Signal groups of the open-loop two-mass experiment: the load, then the voltage",
          "[renders][signals]") {
  // The stepwise-input experiment records the load angle and velocity; its reference is the
  // voltage profile the open-loop controller passes through, drawn with that command.
  const Recording rec = ChannelsOf(ShippedScenario("two_mass_step_input"));
  const std::vector<SignalGroup> plots = PlotGroups(rec);
  CHECK(Ids(plots) == Strings{"load_angle", "load_rate", "commands", "motor_angle", "motor_rate",
                              "motor_effort", "motor_current"});
  REQUIRE(plots.size() == 7);
  CHECK(Traces(rec, plots[0]) == Strings{"y/load/angle:measured", "x/load/angle:true"});
  CHECK(Traces(rec, plots[1]) == Strings{"y/load/rate:measured", "x/load/rate:true"});
  CHECK(Traces(rec, plots[2]) == Strings{"u/motor/voltage:command", "r/motor/voltage:reference"});
  CHECK(plots[2].AxisLabel() == "commands (V)");
  CHECK(Traces(rec, plots[6]) == Strings{"x/motor/current:true"});
  CHECK(plots[6].AxisLabel() == "x/motor/current (A)");

  const std::vector<SignalGroup> overlay = OverlayGroups(rec, {}, {});
  CHECK(Ids(overlay) == Strings{"load_angle", "load_rate", "commands"});
  REQUIRE(overlay.size() == 3);
  CHECK(Labels(overlay[0]) == Strings{"measured", "true"});
  CHECK(overlay[2].title == "voltage commands");
  CHECK(Labels(overlay[2]) == Strings{"motor", "reference"});
  CHECK(overlay[2].traces[1].role == TraceRole::kReference);
}

TEST_CASE("Signal groups of the open-loop cart: position and velocity, then the force",
          "[renders][signals]") {
  const Recording rec = ChannelsOf(ShippedScenario("mass_spring_open_loop"));
  const std::vector<SignalGroup> overlay = OverlayGroups(rec, {}, {});
  CHECK(Ids(overlay) == Strings{"cart_position", "cart_velocity", "commands"});
  REQUIRE(overlay.size() == 3);
  CHECK(Traces(rec, overlay[0]) ==
        Strings{"y/cart/position:measured", "x/cart/position:true"});
  CHECK(Traces(rec, overlay[2]) == Strings{"u/cart/force:command", "r/cart/force:reference"});
  CHECK(Ids(PlotGroups(rec)) ==
        Strings{"cart_position", "cart_velocity", "commands", "cart_effort"});
}

TEST_CASE("Signal groups of the open-loop SCARA: the joints, then torques with their profiles",
          "[renders][signals]") {
  const Recording rec = ChannelsOf(ShippedScenario("scara_open_loop"));
  const std::vector<SignalGroup> plots = PlotGroups(rec);
  CHECK(Ids(plots) == Strings{"joint1_angle", "joint2_angle", "joint1_rate", "joint2_rate",
                              "commands", "joint1_effort", "joint2_effort", "tool"});
  REQUIRE(plots.size() == 8);
  // Commands first (they keep the first colours), then the torque profiles they pass on.
  CHECK(Traces(rec, plots[4]) == Strings{"u/joint1/torque:command", "u/joint2/torque:command",
                                         "r/joint1/torque:reference",
                                         "r/joint2/torque:reference"});
  const std::vector<SignalGroup> overlay = OverlayGroups(rec, {}, {});
  CHECK(Ids(overlay) == Strings{"joint1_angle", "joint2_angle", "joint1_rate", "commands"});
  REQUIRE(overlay.size() == 4);
  CHECK(Labels(overlay[3]) ==
        Strings{"joint1", "joint2", "joint1 reference", "joint2 reference"});
}

TEST_CASE("Signal groups of the LTI plant: the tracked output, the input, the states",
          "[renders][signals]") {
  const Recording rec = ChannelsOf(ShippedScenario("lti_tdc_bhat_sweep"));
  const std::vector<SignalGroup> plots = PlotGroups(rec);
  REQUIRE(plots.size() >= 4);
  CHECK(Traces(rec, plots[0]) == Strings{"r/plant/output:reference", "y/plant/output:measured",
                                         "x/plant/output:true"});
  CHECK(plots[1].id == "commands");
  CHECK(Traces(rec, plots[1]) == Strings{"u/plant/input:command"});
  CHECK(plots[2].id == "errors");
  CHECK(Traces(rec, plots[2]) == Strings{"r/plant/output:error"});
  CHECK(rec.channels[plots[2].traces[0].minus].name == "x/plant/output");
  // The states x/plant/state1..4, then the disturbances.
  std::set<std::string> states;
  for (size_t i = 3; i < plots.size(); ++i) {
    for (const std::string& t : Traces(rec, plots[i])) {
      if (t.starts_with("x/plant/state")) states.insert(t);
    }
  }
  CHECK(states.size() == 4);
  CHECK(plots.back().id.starts_with("disturbances"));

  const std::vector<SignalGroup> overlay = OverlayGroups(rec, {}, {});
  CHECK(Ids(overlay) == Strings{"plant_output", "commands"});
  REQUIRE(overlay.size() == 2);
  CHECK(overlay[1].title == "input commands");
  CHECK(Labels(overlay[1]) == Strings{"plant"});
}

// The channels of the quarter car's layout (models/quarter_car/quarter_car.h), recorded in the
// runner's role order r, u, y, w, x, with the sensors declared body acceleration and
// suspension travel first: what the panel shows follows the sensor order.
Recording QuarterCarChannels(bool actuator) {
  Recording rec;
  std::vector<std::pair<std::string, std::string>> names;
  if (actuator) names.push_back({"u/actuator/force", "N"});
  for (const char* y : {"y/body/acceleration", "y/suspension/position", "y/tyre/deflection",
                        "y/body/velocity", "y/wheel/velocity"}) {
    names.push_back({y, std::string(y).ends_with("acceleration") ? "m/s^2"
                        : std::string(y).ends_with("velocity")   ? "m/s"
                                                                 : "m"});
  }
  if (actuator) names.push_back({"y/actuator/force", "N"});
  names.push_back({"w/road/height", "m"});
  for (const char* x : {"x/wheel/position", "x/wheel/velocity", "x/suspension/position",
                        "x/suspension/velocity", "x/body/position", "x/body/velocity",
                        "x/body/acceleration", "x/tyre/deflection", "x/tyre/load"}) {
    names.push_back({x, ""});
  }
  if (actuator) names.push_back({"x/suspension/effort", "N"});
  for (const auto& [name, unit] : names) {
    Channel c;
    c.name = name;
    c.unit = unit;
    rec.channels.push_back(c);
  }
  rec.time = {0.0, 1.0};
  rec.columns.assign(rec.channels.size(), std::vector<double>{0.0, 1.0});
  return rec;
}

TEST_CASE("The quarter car's panel: body acceleration and suspension travel first",
          "[renders][signals]") {
  // With a force actuator the command u/actuator/force comes before every measurement in the
  // recording, and y/actuator/force exists: the measured groups still follow the sensor order.
  const Recording active = QuarterCarChannels(true);
  const std::vector<SignalGroup> overlay = OverlayGroups(active, {}, {});
  CHECK(Ids(overlay) ==
        Strings{"body_acceleration", "suspension_position", "tyre_deflection", "commands"});
  REQUIRE(overlay.size() == 4);
  CHECK(Traces(active, overlay[0]) ==
        Strings{"y/body/acceleration:measured", "x/body/acceleration:true"});
  CHECK(Traces(active, overlay[1]) ==
        Strings{"y/suspension/position:measured", "x/suspension/position:true"});
  CHECK(Traces(active, overlay[3]) == Strings{"u/actuator/force:command"});
  CHECK(PlotGroups(active)[5].id == "actuator_force");
  // Passive (no command): four measured groups.
  const Recording passive = QuarterCarChannels(false);
  CHECK(Ids(OverlayGroups(passive, {}, {})) ==
        Strings{"body_acceleration", "suspension_position", "tyre_deflection", "body_velocity"});
}

// A recording of controller-owned channels c/<element>/<quantity> with their units.
Recording InternalsOf(const std::vector<std::pair<std::string, std::string>>& names) {
  Recording rec;
  for (const auto& [name, unit] : names) {
    Channel c;
    c.name = name;
    c.unit = unit;
    rec.channels.push_back(c);
  }
  rec.time = {0.0, 1.0};
  rec.columns.assign(rec.channels.size(), std::vector<double>{0.0, 1.0});
  return rec;
}

// The groups of role c, in order.
std::vector<SignalGroup> ControllerPlots(const Recording& rec) {
  std::vector<SignalGroup> out;
  for (const SignalGroup& g : PlotGroups(rec)) {
    if (g.id.starts_with("controller")) out.push_back(g);
  }
  return out;
}

TEST_CASE("Controller families: digits and a shared band suffix removed, letters together",
          "[renders][signals][internals]") {
  const Strings peers = {"gain_a3", "gain_d3", "gain_d2", "gain_d1", "identification_error",
                         "model_output", "jacobian", "weight1", "weight2", "c0", "c1", "d1",
                         "d2"};
  CHECK(ControllerFamily("gain_a3", peers) == "gain");
  CHECK(ControllerFamily("gain_d1", peers) == "gain");
  CHECK(ControllerFamily("weight2", peers) == "weight");
  CHECK(ControllerFamily("identification_error", peers) == "identification_error");
  CHECK(ControllerFamily("model_output", peers) == "model_output");
  CHECK(ControllerFamily("jacobian", peers) == "jacobian");
  CHECK(ControllerFamily("c0", peers) == "c_d");
  CHECK(ControllerFamily("d2", peers) == "c_d");
  // A prefix only one quantity has is no family; one letter alone keeps its name.
  CHECK(ControllerFamily("gain_a3", {"gain_a3", "weight1"}) == "gain_a");
  CHECK(ControllerFamily("c0", {"c0", "c1", "weight1"}) == "c");
  CHECK(ControllerFamily("k", {"k", "c0"}) == "k");
}

TEST_CASE("The wavenet PID's internals: one plot per family, distinct colours, short labels",
          "[renders][signals][internals]") {
  const Recording rec = ChannelsOf(ShippedScenario("dc_motor_wavenet"));
  const std::vector<SignalGroup> plots = ControllerPlots(rec);
  CHECK(Ids(plots) == Strings{"controller_gain", "controller_identification_error",
                              "controller_model_output", "controller_jacobian",
                              "controller_weight", "controller_dilation",
                              "controller_translation", "controller_c_d"});
  REQUIRE(plots.size() == 8);
  CHECK(Labels(plots[0]) == Strings{"gain_a3", "gain_d3", "gain_d2", "gain_d1"});
  CHECK(plots[0].title == "controller gain");
  CHECK(plots[0].AxisLabel() == "controller gain (V/rad)");
  CHECK(Labels(plots[1]) == Strings{"c/plant/identification_error"});
  CHECK(plots[1].AxisLabel() == "c/plant/identification_error (rad)");
  CHECK(Labels(plots[4]) == Strings{"weight1", "weight2", "weight3", "weight4", "weight5"});
  CHECK(plots[5].unit == "s");
  CHECK(Labels(plots[7]) == Strings{"c0", "c1", "d1", "d2"});
  CHECK(plots[7].title == "controller c, d");
  size_t internals = 0;
  for (const Channel& c : rec.channels) internals += c.name.starts_with("c/");
  size_t drawn = 0;
  for (const SignalGroup& g : plots) {
    INFO(g.id);
    drawn += g.traces.size();
    // Every trace of a plot has its own palette colour (TraceColor of kOther by position).
    CHECK(g.traces.size() <= static_cast<size_t>(kPaletteColors));
    for (const GroupTrace& t : g.traces) CHECK(t.role == TraceRole::kOther);
    // One unit per plot.
    for (const GroupTrace& t : g.traces) CHECK(rec.channels[t.column].unit == g.unit);
  }
  CHECK(internals == 26);
  CHECK(drawn == internals);
}

TEST_CASE("A controller family larger than the palette is split, and several loops are named",
          "[renders][signals][internals]") {
  std::vector<std::pair<std::string, std::string>> names;
  for (const char* element : {"joint1", "joint2"}) {
    for (int i = 1; i <= 10; ++i) {
      names.push_back({fmt::format("c/{}/weight{}", element, i), "-"});
    }
    names.push_back({fmt::format("c/{}/jacobian", element), "-/-"});
  }
  const Recording rec = InternalsOf(names);
  const std::vector<SignalGroup> plots = ControllerPlots(rec);
  CHECK(Ids(plots) == Strings{"controller_joint1_weight", "controller_joint1_weight_2",
                              "controller_joint1_jacobian", "controller_joint2_weight",
                              "controller_joint2_weight_2", "controller_joint2_jacobian"});
  REQUIRE(plots.size() == 6);
  CHECK(plots[0].traces.size() == static_cast<size_t>(kPaletteColors));
  CHECK(plots[1].traces.size() == 10 - static_cast<size_t>(kPaletteColors));
  CHECK(plots[0].title == "controller joint1 weight (1 of 2)");
  CHECK(Labels(plots[1]) == Strings{"weight9", "weight10"});
  // render.signals naming internals: the same families.
  const std::vector<SignalGroup> overlay =
      OverlayGroups(rec, {}, {"c/joint1/weight1", "c/joint1/weight2", "c/joint1/jacobian"});
  CHECK(Ids(overlay) == Strings{"controller_weight", "controller_jacobian"});
}

TEST_CASE("Signal groups of every shipped scenario: outputs first, then commands",
          "[renders][signals]") {
  int scenarios = 0;
  const std::string dir = std::string(LB_SOURCE_DIR) + "/bench/scenarios";
  for (const auto& entry : fs::directory_iterator(dir)) {
    if (entry.path().extension() != ".toml") continue;
    ++scenarios;
    INFO(entry.path().filename().string());
    const Recording rec = ChannelsOf(entry.path().string());
    const std::vector<SignalGroup> plots = PlotGroups(rec);
    // File names are unique.
    const std::vector<std::string> ids = Ids(plots);
    CHECK(std::set<std::string>(ids.begin(), ids.end()).size() == ids.size());
    const auto commands = std::find(ids.begin(), ids.end(), "commands") - ids.begin();
    std::map<std::string, int> drawn;  // channel -> groups drawing it (errors aside)
    for (size_t g = 0; g < plots.size(); ++g) {
      for (const GroupTrace& t : plots[g].traces) {
        if (t.role == TraceRole::kError) continue;
        const std::string& name = rec.channels[t.column].name;
        ++drawn[name];
        const ChannelName n = SplitChannelName(name);
        INFO(name << " in " << plots[g].id);
        // Every measured quantity comes before the commands.
        if (n.role == "y") CHECK(static_cast<long>(g) < commands);
        // A reference is with its output, or (an open-loop command source) with its command.
        if (n.role == "r") {
          const bool with_output =
              FindChannel(rec, "y/" + n.element + "/" + n.quantity) >= 0 ||
              FindChannel(rec, "x/" + n.element + "/" + n.quantity) >= 0;
          CHECK(plots[g].traces.size() >= 2);
          CHECK((with_output ? static_cast<long>(g) < commands
                             : plots[g].id.starts_with("commands")));
        }
      }
    }
    // Every recorded channel is drawn exactly once.
    for (const Channel& c : rec.channels) {
      INFO(c.name);
      CHECK(drawn[c.name] == 1);
    }
    // The panel: outputs (each holding a measured or true trace), then one commands group;
    // no channel twice.
    const std::vector<SignalGroup> overlay = OverlayGroups(rec, {}, {});
    REQUIRE(!overlay.empty());
    std::set<int> columns;
    size_t traces = 0;
    for (size_t g = 0; g < overlay.size(); ++g) {
      // At most one commands group, the last (a passive model has none).
      const bool command = overlay[g].traces[0].role == TraceRole::kCommand;
      if (command) CHECK(g + 1 == overlay.size());
      if (!command) {
        CHECK(std::any_of(overlay[g].traces.begin(), overlay[g].traces.end(),
                          [](const GroupTrace& t) {
                            return t.role == TraceRole::kMeasured || t.role == TraceRole::kTrue;
                          }));
      }
      for (const GroupTrace& t : overlay[g].traces) {
        columns.insert(t.column);
        ++traces;
      }
    }
    CHECK(columns.size() == traces);
  }
  CHECK(scenarios >= 10);
}

}  // namespace
}  // namespace lb
