#include "bench/run/runner.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <chrono>
#include <cmath>

#include "bench/core/rng.h"
#include "controllers/registry.h"
#include "models/registry.h"

namespace lb {
namespace {

bool Matches(const std::string& name, const std::vector<std::string>& patterns) {
  if (patterns.empty()) return true;
  for (const std::string& p : patterns) {
    if (!p.empty() && p.back() == '*') {
      if (name.compare(0, p.size() - 1, p, 0, p.size() - 1) == 0) return true;
    } else if (p == name) {
      return true;
    }
  }
  return false;
}

}  // namespace

RunSetup BuildRun(const Scenario& s, const std::string& engine_in,
                  std::unique_ptr<Controller> controller) {
  const std::string engine = engine_in.empty() ? s.physics.engine : engine_in;
  const std::string where = s.source_file.empty() ? s.name : s.source_file;
  RunSetup run;
  run.engine = engine;
  const ModelEntry model_entry = FindModel(s.model.type);
  const std::vector<std::string> engines = ModelEngines(model_entry);
  if (std::find(engines.begin(), engines.end(), engine) == engines.end()) {
    throw ConfigError(fmt::format("{}: model '{}' has no engine '{}'; its engines are: {}",
                                  where, s.model.type, engine, fmt::join(engines, ", ")));
  }
  ModelBuild build{engine, s.physics.step, s.physics.options, s.seed};
  try {
    run.model = MakeModel(model_entry, s.model.params, build);
  } catch (const ConfigError& e) {
    throw ConfigError(fmt::format("{}: [model] {}: {}", s.Where("model"), s.model.type, e.what()));
  }
  const Model& m = *run.model;

  // References: one source per scenario channel; the unit comes from the matching
  // measurement (or command, for open-loop sources).
  for (const auto& [name, spec] : s.references) {
    const ChannelName parts = SplitChannelName(name);
    std::string unit;
    const int yi = m.measurements().Find("y/" + parts.element + "/" + parts.quantity);
    const int ui = m.commands().Find("u/" + parts.element + "/" + parts.quantity);
    if (yi >= 0) {
      unit = m.measurements()[yi].unit;
    } else if (ui >= 0) {
      unit = m.commands()[ui].unit;
    } else {
      // A reference must be something the model measures or is commanded with.
      std::string allowed;
      for (const SignalLayout* l : {&m.measurements(), &m.commands()}) {
        for (const Channel& c : l->channels()) {
          const ChannelName p = SplitChannelName(c.name);
          allowed += (allowed.empty() ? "" : ", ") + ("r/" + p.element + "/" + p.quantity);
        }
      }
      throw ConfigError(fmt::format(
          "{}: references.\"{}\": model '{}' has no measurement y/{}/{} nor command u/{}/{} "
          "to pair it with; references allowed: {}",
          s.Where("references." + name), name, s.model.type, parts.element, parts.quantity,
          parts.element, parts.quantity, allowed));
    }
    run.reference_layout.Add({name, unit, -INFINITY, INFINITY, "reference"});
    run.references.push_back(Source::Build(spec, s.base_dir, DeriveSeed(s.seed, name)));
  }
  // Disturbances: the model declares them; the scenario may drive any of them (others are 0).
  run.disturbance_source.assign(m.disturbances().size(), -1);
  for (const auto& [name, spec] : s.disturbances) {
    const int di = m.disturbances().Find(name);
    if (di < 0) {
      throw ConfigError(fmt::format(
          "{}: disturbances.\"{}\": model '{}' has no such disturbance input; it has: {}",
          s.Where("disturbances." + name),
          name, s.model.type,
          m.disturbances().empty() ? std::string("(none)") : m.disturbances().Names()));
    }
    run.disturbance_source[di] = static_cast<int>(run.disturbances.size());
    run.disturbances.push_back(Source::Build(spec, s.base_dir, DeriveSeed(s.seed, name)));
  }

  // Controller: the caller's, or the scenario's from the registry.
  run.controller = controller ? std::move(controller)
                              : FindController(s.controller.type).make(s.controller.params);
  ControllerSetup setup{s.controller.period, m.measurements(), run.reference_layout,
                        m.commands(), s.duration};
  try {
    run.controller->Configure(setup);
  } catch (const KeyError& e) {
    throw ConfigError(fmt::format("{}: [controller] controller.params.{}: {}",
                                  s.Where("controller.params." + e.key()), e.key(), e.what()));
  } catch (const ConfigError& e) {
    throw ConfigError(
        fmt::format("{}: [controller] {}", s.Where("controller.params.loops"), e.what()));
  }

  // Controller-owned channels must be role c, named c/<element>/<quantity>, and unique.
  const SignalLayout& internals = run.controller->internals();
  for (const Channel& c : internals.channels()) {
    const ChannelName parts = SplitChannelName(c.name);
    if (parts.role != "c" || parts.element.empty() || parts.quantity.empty() ||
        internals.Find(c.name) != &c - internals.channels().data()) {
      throw ConfigError(fmt::format("{}: [controller] {}: internal channel '{}' is not a unique "
                                    "c/<element>/<quantity> name",
                                    s.Where("controller"), s.controller.type, c.name));
    }
  }

  // Recorded channels, in row order r, u, y, w, x, c.
  std::vector<Channel> all;
  const SignalLayout* layouts[] = {&run.reference_layout, &m.commands(), &m.measurements(),
                                   &m.disturbances(), &m.truth(), &internals};
  for (const SignalLayout* l : layouts) {
    all.insert(all.end(), l->channels().begin(), l->channels().end());
  }
  for (const std::string& p : s.record.channels) {
    bool any = false;
    for (const Channel& c : all) any |= Matches(c.name, {p});
    if (!any) {
      std::string names;
      for (const Channel& c : all) names += (names.empty() ? "" : ", ") + c.name;
      throw ConfigError(fmt::format("{}: record.channels: '{}' matches no channel; channels "
                                    "are: {}",
                                    s.Where("record.channels"), p, names));
    }
  }
  for (size_t i = 0; i < all.size(); ++i) {
    if (Matches(all[i].name, s.record.channels)) {
      run.recorded.push_back(all[i]);
      run.recorded_index.push_back(static_cast<int>(i));
    }
  }
  return run;
}

RunResult RunScenario(const Scenario& s, const std::string& engine, const ProgressFn& progress,
                      const FrameHook& frames) {
  RunSetup run = BuildRun(s, engine);
  return RunScenario(s, run, progress, frames);
}

RunResult RunScenario(const Scenario& s, RunSetup& run, const ProgressFn& progress,
                      const FrameHook& frames) {
  Model& model = *run.model;
  Controller& controller = *run.controller;

  const int nr = run.reference_layout.size(), nu = model.commands().size(),
            ny = model.measurements().size(), nw = model.disturbances().size(),
            nx = model.truth().size(), nc = controller.internals().size();
  const int64_t total = s.TotalSteps();
  const int64_t n_ctrl = s.StepsPerControl();
  const int64_t n_rec = s.StepsPerRecord();
  const int64_t delay = s.controller.delay_steps;
  const double h = s.physics.step;
  const double limit = s.physics.divergence_limit;

  Eigen::VectorXd r(nr), u(nu), y(ny), w(nw), w_rate(nw), x(nx), u_new(nu), internal(nc);
  const int ns = model.state_truth_size();
  Eigen::VectorXd row(nr + nu + ny + nw + nx + nc), rec_row(run.recorded.size());
  // Commands computed at tick k are applied from tick k + delay: a ring of pending commands.
  const int64_t ring = delay / n_ctrl + 2;
  Eigen::MatrixXd pending(nu, ring);
  std::vector<int64_t> pending_tick(ring, -1);
  int64_t pending_head = 0, pending_count = 0;

  Recorder recorder(run.recorded, static_cast<size_t>(total / n_rec + 2));
  RunResult result;
  result.engine = run.engine;
  result.engine_description = model.EngineDescription();

  model.Reset();
  controller.Reset();
  u.setZero();
  y.setZero();
  internal.setZero();
  if (nc > 0) controller.ReadInternals(internal);

  // Channel names in row order, for the divergence report.
  auto channel_at = [&](int i) -> const Channel& {
    if (i < nr) return run.reference_layout[i];
    i -= nr;
    if (i < nu) return model.commands()[i];
    i -= nu;
    if (i < ny) return model.measurements()[i];
    i -= ny;
    if (i < nw) return model.disturbances()[i];
    i -= nw;
    if (i < nx) return model.truth()[i];
    return controller.internals()[i - nx];
  };
  auto first_bad = [&](const Eigen::Ref<const Eigen::VectorXd>& v, int offset) {
    for (int i = 0; i < v.size(); ++i) {
      if (!std::isfinite(v[i]) || std::abs(v[i]) > limit) return offset + i;
    }
    return -1;
  };

  const auto t_start = std::chrono::steady_clock::now();
  auto last_progress = t_start;
  int64_t k = 0;
  size_t next_frame = 0;
  for (;; ++k) {
    const double t = static_cast<double>(k) * h;
    for (int i = 0; i < nr; ++i) r[i] = run.references[i].Value(t);
    for (int i = 0; i < nw; ++i) {
      const int src = run.disturbance_source[i];
      w[i] = src >= 0 ? run.disturbances[src].Value(t) : 0.0;
      w_rate[i] = src >= 0 ? run.disturbances[src].Derivative(t) : 0.0;
    }
    model.SetDisturbances(w, w_rate);  // what Measure and GetTruth read of them at t
    int bad = -1;
    if (k % n_ctrl == 0) {
      model.Measure(y);
      bad = first_bad(y, nr + nu);
      if (bad < 0) {
        controller.Step(t, y, r, u_new);
        if (nc > 0) {
          controller.ReadInternals(internal);
          bad = first_bad(internal, nr + nu + ny + nw + nx);
        }
        if (bad < 0) bad = first_bad(u_new, nr);
      }
      if (bad < 0) {
        if (delay == 0) {
          u = u_new;
        } else {
          const int64_t slot = (pending_head + pending_count) % ring;
          pending.col(slot) = u_new;
          pending_tick[slot] = k + delay;
          ++pending_count;
        }
      }
    }
    while (pending_count > 0 && pending_tick[pending_head] <= k) {
      u = pending.col(pending_head);
      pending_head = (pending_head + 1) % ring;
      --pending_count;
    }
    // The model's state every tick; the channels derived from it (body points, closure gaps)
    // where a row is recorded.
    model.GetStateTruth(x.head(ns));
    if (bad < 0) bad = first_bad(x.head(ns), nr + nu + ny + nw);
    if (k % n_rec == 0 || bad >= 0) {
      if (ns < nx) {
        model.GetTruth(x);
        if (bad < 0) bad = first_bad(x, nr + nu + ny + nw);
      }
      row << r, u, y, w, x, internal;
      for (size_t c = 0; c < run.recorded_index.size(); ++c) {
        rec_row[c] = row[run.recorded_index[c]];
      }
      recorder.Append(t, rec_row.data());
    }
    while (next_frame < frames.ticks.size() && frames.ticks[next_frame] <= k) {
      if (frames.ticks[next_frame] == k && frames.on_frame) frames.on_frame(t, model);
      ++next_frame;
    }
    if (bad >= 0) {
      result.diverged = true;
      result.diverged_at = t;
      result.diverged_channel = channel_at(bad).name;
      break;
    }
    if (k == total) break;
    model.Step(u, w, w_rate);
    if (progress && (k & 4095) == 0) {
      const auto now = std::chrono::steady_clock::now();
      if (now - last_progress > std::chrono::milliseconds(250)) {
        progress(static_cast<double>(k) / static_cast<double>(total));
        last_progress = now;
      }
    }
  }
  result.steps = k;
  result.simulated_s = static_cast<double>(k) * h;
  result.wall_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  result.recording = recorder.Take();
  return result;
}

}  // namespace lb
