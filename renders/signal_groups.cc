#include "renders/signal_groups.h"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>

#include "bench/core/error.h"
#include "bench/core/signal.h"

namespace lb {
namespace {

std::string SafeId(std::string s) {
  for (char& c : s) {
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '-') c = '_';
  }
  return s;
}

// Splits `traces` into groups of one unit each: "<id>", "<id>_2", ...
void AddByUnit(const Recording& rec, const UnitMap& units, const std::string& id,
               const std::string& title, const std::vector<GroupTrace>& traces,
               std::vector<SignalGroup>* out) {
  std::vector<SignalGroup> groups;
  for (const GroupTrace& t : traces) {
    const std::string unit = ChannelUnit(rec, t.column, units);
    SignalGroup* g = nullptr;
    for (SignalGroup& existing : groups) {
      if (existing.unit == unit) g = &existing;
    }
    if (!g) {
      groups.push_back(SignalGroup{
          groups.empty() ? id : fmt::format("{}_{}", id, groups.size() + 1), title, unit, {}});
      g = &groups.back();
    }
    g->traces.push_back(t);
  }
  out->insert(out->end(), groups.begin(), groups.end());
}

struct Parsed {
  int column;
  ChannelName name;
};

std::vector<Parsed> Parse(const Recording& rec) {
  std::vector<Parsed> out;
  for (size_t c = 0; c < rec.channels.size(); ++c) {
    out.push_back({static_cast<int>(c), SplitChannelName(rec.channels[c].name)});
  }
  return out;
}

// The channels of one element and quantity E/Q, by role (-1 where not recorded).
struct Quantity {
  ChannelName name;  ///< Element and quantity (the role is that of the first channel seen).
  int r = -1, y = -1, x = -1, u = -1;
};

// What the recording holds per E/Q, in the order each E/Q first appears.
std::vector<Quantity> Quantities(const std::vector<Parsed>& parsed) {
  std::vector<Quantity> out;
  std::map<std::string, size_t> index;
  for (const Parsed& p : parsed) {
    const std::string& role = p.name.role;
    if (role != "r" && role != "y" && role != "x" && role != "u") continue;
    const std::string key = p.name.element + "/" + p.name.quantity;
    auto it = index.find(key);
    if (it == index.end()) {
      it = index.emplace(key, out.size()).first;
      out.push_back(Quantity{p.name});
    }
    Quantity& q = out[it->second];
    int* slot = role == "r" ? &q.r : role == "y" ? &q.y : role == "x" ? &q.x : &q.u;
    if (*slot < 0) *slot = p.column;
  }
  return out;
}

// A quantity the run measures: y/E/Q, or a reference tracked on its truth alone (r and x,
// no y). A reference with neither y nor x is a command source (with u/E/Q) or stands alone.
bool IsOutput(const Quantity& q) { return q.y >= 0 || (q.r >= 0 && q.x >= 0); }
bool IsCommandSource(const Quantity& q) { return !IsOutput(q) && q.r >= 0 && q.u >= 0; }

// One output: its reference (if any), measured and true channels ("E_Q", "E Q").
SignalGroup OutputGroup(const Recording& rec, const UnitMap& units, const Quantity& q) {
  SignalGroup g;
  g.id = SafeId(q.name.element + "_" + q.name.quantity);
  g.title = q.name.element + " " + q.name.quantity;
  const int any = q.r >= 0 ? q.r : q.y >= 0 ? q.y : q.x;
  g.unit = ChannelUnit(rec, any, units);
  if (q.r >= 0) g.traces.push_back({q.r, -1, "reference", TraceRole::kReference});
  if (q.y >= 0) g.traces.push_back({q.y, -1, "measured", TraceRole::kMeasured});
  if (q.x >= 0) g.traces.push_back({q.x, -1, "true", TraceRole::kTrue});
  return g;
}

// The output groups: first those with a reference (the tracked outputs, in the order of
// the references), then the other measured quantities in the order of their measurement
// channels y/E/Q (the model's sensor order, whatever other channels of the same E/Q, such as
// an actuator's command u/E/Q, come earlier); then a reference that is neither tracked nor a
// command source, on its own.
std::vector<SignalGroup> OutputGroups(const Recording& rec, const UnitMap& units,
                                      const std::vector<Parsed>& parsed,
                                      const std::vector<Quantity>& quantities) {
  std::vector<SignalGroup> out;
  for (const Parsed& p : parsed) {
    if (p.name.role != "r") continue;
    for (const Quantity& q : quantities) {
      if (q.r == p.column && IsOutput(q)) out.push_back(OutputGroup(rec, units, q));
    }
  }
  for (const Parsed& p : parsed) {
    if (p.name.role != "y") continue;
    for (const Quantity& q : quantities) {
      if (q.y == p.column && q.r < 0) out.push_back(OutputGroup(rec, units, q));
    }
  }
  for (const Quantity& q : quantities) {
    if (q.r >= 0 && !IsOutput(q) && !IsCommandSource(q)) out.push_back(OutputGroup(rec, units, q));
  }
  return out;
}

// The commands u/*, then, in the same order, the references they are the open-loop output of
// (r/E/Q of a command source), labelled by channel name. Commands first: they keep the first
// colours and a legend that runs out of room drops references, not commands.
std::vector<GroupTrace> CommandTraces(const Recording& rec, const std::vector<Parsed>& parsed,
                                      const std::vector<Quantity>& quantities) {
  std::vector<GroupTrace> out, sources;
  for (const Parsed& p : parsed) {
    if (p.name.role != "u") continue;
    out.push_back({p.column, -1, rec.channels[p.column].name, TraceRole::kCommand});
    for (const Quantity& q : quantities) {
      if (q.u == p.column && IsCommandSource(q)) {
        sources.push_back({q.r, -1, rec.channels[q.r].name, TraceRole::kReference});
      }
    }
  }
  out.insert(out.end(), sources.begin(), sources.end());
  return out;
}

// True channels x/E/Q of quantities that are not outputs (a motor's angle and current, a
// tool point, an actuator's effort, a transfer function's states), per element and unit:
// "E_Q" for one quantity, "E" (title E) for several; labelled by channel name.
std::vector<SignalGroup> StateGroups(const Recording& rec, const UnitMap& units,
                                     const std::vector<Quantity>& quantities) {
  std::vector<SignalGroup> out;
  std::vector<std::string> quantity_of;  // per group: its quantity, "" once mixed
  for (const Quantity& q : quantities) {
    if (q.x < 0 || IsOutput(q)) continue;
    const std::string unit = ChannelUnit(rec, q.x, units);
    size_t g = 0;
    while (g < out.size() &&
           !(SplitChannelName(rec.channels[out[g].traces[0].column].name).element ==
                 q.name.element &&
             out[g].unit == unit)) {
      ++g;
    }
    if (g == out.size()) {
      out.push_back(SignalGroup{SafeId(q.name.element + "_" + q.name.quantity),
                                q.name.element + " " + q.name.quantity, unit, {}});
      quantity_of.push_back(q.name.quantity);
    } else if (quantity_of[g] != q.name.quantity) {
      out[g].id = SafeId(q.name.element);
      out[g].title = q.name.element;
      quantity_of[g].clear();
    }
    out[g].traces.push_back({q.x, -1, rec.channels[q.x].name, TraceRole::kTrue});
  }
  return out;
}

// Group ids name files (plots/<id>.png): a repeated id gets "_2", "_3", ...
void MakeIdsUnique(std::vector<SignalGroup>* groups) {
  std::map<std::string, int> seen;
  for (SignalGroup& g : *groups) {
    const int n = ++seen[g.id];
    if (n > 1) g.id = fmt::format("{}_{}", g.id, n);
  }
}

// Overlay legends are short: commands of one quantity are titled "<quantity> commands" and
// labelled by element ("joint1").
void ShortenCommandLabels(const Recording& rec, std::vector<SignalGroup>* groups) {
  for (SignalGroup& g : *groups) {
    if (g.traces.empty() || g.traces[0].role != TraceRole::kCommand) continue;
    const std::string q = SplitChannelName(rec.channels[g.traces[0].column].name).quantity;
    bool same = !q.empty();
    for (const GroupTrace& t : g.traces) {
      same = same && SplitChannelName(rec.channels[t.column].name).quantity == q;
    }
    if (!same) continue;
    g.title = q + " commands";
    std::vector<std::string> elements;
    for (const GroupTrace& t : g.traces) {
      const std::string e = SplitChannelName(rec.channels[t.column].name).element;
      if (std::find(elements.begin(), elements.end(), e) == elements.end()) elements.push_back(e);
    }
    for (GroupTrace& t : g.traces) {
      const std::string e = SplitChannelName(rec.channels[t.column].name).element;
      if (t.role != TraceRole::kReference) {
        t.label = e;
      } else {
        t.label = elements.size() == 1 ? "reference" : e + " reference";
      }
    }
  }
}

std::vector<GroupTrace> RoleTraces(const std::vector<Parsed>& parsed, const Recording& rec,
                                   const std::string& role, TraceRole kind) {
  std::vector<GroupTrace> out;
  for (const Parsed& p : parsed) {
    if (p.name.role == role) out.push_back({p.column, -1, rec.channels[p.column].name, kind});
  }
  return out;
}

// Trailing digits removed ("weight3" -> "weight", "c0" -> "c"); the name itself if nothing
// would be left.
std::string WithoutIndex(const std::string& quantity) {
  size_t end = quantity.size();
  while (end > 0 && std::isdigit(static_cast<unsigned char>(quantity[end - 1]))) --end;
  return end == 0 ? quantity : quantity.substr(0, end);
}

// The part before the last '_' of the index-free name ("gain_a3" -> "gain"), "" without one.
std::string Prefix(const std::string& quantity) {
  const std::string stem = WithoutIndex(quantity);
  const size_t cut = stem.rfind('_');
  return cut == std::string::npos || cut == 0 ? "" : stem.substr(0, cut);
}

// The family before one-letter families merge: the prefix if shared, else the stem.
std::string FamilyStem(const std::string& quantity, const std::vector<std::string>& quantities) {
  const std::string prefix = Prefix(quantity);
  if (!prefix.empty()) {
    const auto shared = std::count_if(quantities.begin(), quantities.end(),
                                      [&](const std::string& q) { return Prefix(q) == prefix; });
    if (shared >= 2) return prefix;
  }
  return WithoutIndex(quantity);
}

// Controller-owned channels c/E/Q in groups of one element, unit and family (see PlotGroups),
// at most kPaletteColors traces each, labelled by quantity ("weight3") or, a quantity alone, by
// channel name.
std::vector<SignalGroup> ControllerGroups(const Recording& rec, const UnitMap& units,
                                          const std::vector<GroupTrace>& traces) {
  struct Member {
    GroupTrace trace;
    ChannelName name;
    std::string unit;
  };
  std::vector<Member> members;
  std::vector<std::string> elements;
  for (const GroupTrace& t : traces) {
    Member m{t, SplitChannelName(rec.channels[t.column].name), ChannelUnit(rec, t.column, units)};
    if (std::find(elements.begin(), elements.end(), m.name.element) == elements.end()) {
      elements.push_back(m.name.element);
    }
    members.push_back(std::move(m));
  }
  // Families in the order of their first channel.
  struct Family {
    std::string element, unit, name;
    std::vector<GroupTrace> traces;
  };
  std::vector<Family> families;
  for (const Member& m : members) {
    std::vector<std::string> peers;  // quantities of the same element and unit
    for (const Member& other : members) {
      if (other.name.element == m.name.element && other.unit == m.unit) {
        peers.push_back(other.name.quantity);
      }
    }
    const std::string family = ControllerFamily(m.name.quantity, peers);
    auto it = std::find_if(families.begin(), families.end(), [&](const Family& f) {
      return f.element == m.name.element && f.unit == m.unit && f.name == family;
    });
    if (it == families.end()) {
      families.push_back(Family{m.name.element, m.unit, family, {}});
      it = families.end() - 1;
    }
    GroupTrace t = m.trace;
    t.label = m.name.quantity;
    it->traces.push_back(t);
  }
  std::vector<SignalGroup> out;
  for (Family& f : families) {
    const std::string base = elements.size() > 1 ? f.element + "_" + f.name : f.name;
    // "gain", "identification error"; letter families "c, d".
    bool letters = f.name.size() % 2 == 1;
    for (size_t i = 0; i < f.name.size() && letters; ++i) {
      letters = (i % 2 == 1) == (f.name[i] == '_');
    }
    std::string words = f.name;
    if (letters) {
      words.clear();
      for (size_t i = 0; i < f.name.size(); i += 2) words += (i ? ", " : "") + f.name.substr(i, 1);
    }
    std::replace(words.begin(), words.end(), '_', ' ');
    const std::string title = "controller " + (elements.size() > 1 ? f.element + " " : "") + words;
    if (f.traces.size() == 1) f.traces[0].label = rec.channels[f.traces[0].column].name;
    const size_t parts = (f.traces.size() + kPaletteColors - 1) / kPaletteColors;
    for (size_t p = 0; p < parts; ++p) {
      SignalGroup g;
      g.id = SafeId("controller_" + base) + (p == 0 ? "" : fmt::format("_{}", p + 1));
      g.title = parts == 1 ? title : fmt::format("{} ({} of {})", title, p + 1, parts);
      g.unit = f.unit;
      const auto from = f.traces.begin() + static_cast<long>(p * kPaletteColors);
      const auto to =
          f.traces.begin() + static_cast<long>(std::min(f.traces.size(), (p + 1) * kPaletteColors));
      g.traces.assign(from, to);
      out.push_back(std::move(g));
    }
  }
  return out;
}

}  // namespace

std::string ControllerFamily(const std::string& quantity,
                             const std::vector<std::string>& quantities) {
  const std::string stem = FamilyStem(quantity, quantities);
  if (stem.size() != 1) return stem;
  // Indexed one-letter quantities (c0, c1, d1, d2): one family of all such letters.
  std::string letters;
  for (const std::string& q : quantities) {
    const std::string s = FamilyStem(q, quantities);
    if (s.size() == 1 && s != q && letters.find(s) == std::string::npos) {
      letters += (letters.empty() ? "" : "_") + s;
    }
  }
  return letters.empty() || stem == quantity ? stem : letters;
}

std::string SignalGroup::AxisLabel() const {
  // A group of one channel is labelled by the channel's name.
  const bool one_channel = traces.size() == 1 && traces[0].label.find('/') != std::string::npos;
  const std::string name = one_channel ? traces[0].label : title;
  return unit.empty() ? name : fmt::format("{} ({})", name, unit);
}

int FindChannel(const Recording& rec, const std::string& name) {
  for (size_t i = 0; i < rec.channels.size(); ++i) {
    if (rec.channels[i].name == name) return static_cast<int>(i);
  }
  return -1;
}

std::string ChannelUnit(const Recording& rec, int c, const UnitMap& units) {
  if (c < 0 || c >= static_cast<int>(rec.channels.size())) return "";
  auto it = units.find(rec.channels[c].name);
  if (it != units.end()) return it->second;
  return rec.channels[c].unit;
}

double TraceValue(const Recording& rec, const GroupTrace& t, size_t i) {
  const double v = rec.columns[t.column][i];
  return t.minus >= 0 ? v - rec.columns[t.minus][i] : v;
}

std::vector<SignalGroup> PlotGroups(const Recording& rec, const UnitMap& units) {
  const std::vector<Parsed> parsed = Parse(rec);
  const std::vector<Quantity> quantities = Quantities(parsed);
  std::vector<SignalGroup> out = OutputGroups(rec, units, parsed, quantities);
  std::vector<GroupTrace> errors;
  for (const Parsed& p : parsed) {
    if (p.name.role != "r") continue;
    for (const Quantity& q : quantities) {
      if (q.r != p.column || !IsOutput(q)) continue;
      errors.push_back({q.r, q.x >= 0 ? q.x : q.y,
                        fmt::format("{} {}: r - {}", q.name.element, q.name.quantity,
                                    q.x >= 0 ? "x" : "y"),
                        TraceRole::kError});
    }
  }
  AddByUnit(rec, units, "commands", "commands", CommandTraces(rec, parsed, quantities), &out);
  AddByUnit(rec, units, "errors", "tracking errors", errors, &out);
  const std::vector<SignalGroup> states = StateGroups(rec, units, quantities);
  out.insert(out.end(), states.begin(), states.end());
  AddByUnit(rec, units, "disturbances", "disturbances",
            RoleTraces(parsed, rec, "w", TraceRole::kOther), &out);
  // Controller-owned channels (role c: adapted gains, identification errors, ...), by family.
  const std::vector<SignalGroup> internals =
      ControllerGroups(rec, units, RoleTraces(parsed, rec, "c", TraceRole::kOther));
  out.insert(out.end(), internals.begin(), internals.end());
  MakeIdsUnique(&out);
  return out;
}

std::vector<SignalGroup> OverlayGroups(const Recording& rec, const UnitMap& units,
                                       const std::vector<std::string>& signals, int max_groups,
                                       const std::string& key) {
  const std::vector<Parsed> parsed = Parse(rec);
  std::vector<SignalGroup> out;
  if (signals.empty()) {
    const std::vector<Quantity> quantities = Quantities(parsed);
    std::vector<SignalGroup> outputs = OutputGroups(rec, units, parsed, quantities);
    if (outputs.empty()) outputs = StateGroups(rec, units, quantities);
    std::vector<SignalGroup> commands;
    AddByUnit(rec, units, "commands", "commands", CommandTraces(rec, parsed, quantities),
              &commands);
    const int room = std::max(1, max_groups - (commands.empty() ? 0 : 1));
    for (int i = 0; i < static_cast<int>(outputs.size()) && i < room; ++i) {
      out.push_back(outputs[i]);
    }
    if (!commands.empty()) out.push_back(commands[0]);
    ShortenCommandLabels(rec, &out);
    return out;
  }
  // Named channels: r/y/x of one element and quantity share a group; u, w and c by unit.
  std::vector<GroupTrace> commands, disturbances, internals;
  std::map<std::string, size_t> index;
  for (const std::string& name : signals) {
    const int c = FindChannel(rec, name);
    if (c < 0) {
      std::string known;
      for (const Channel& ch : rec.channels) known += (known.empty() ? "" : ", ") + ch.name;
      throw ConfigError(fmt::format("{}: no recorded channel '{}'; recorded: {}", key, name,
                                    known.empty() ? "(none)" : known));
    }
    const ChannelName n = SplitChannelName(name);
    if (n.role == "u") {
      commands.push_back({c, -1, name, TraceRole::kCommand});
      continue;
    }
    if (n.role == "w") {
      disturbances.push_back({c, -1, name, TraceRole::kOther});
      continue;
    }
    if (n.role == "c") {
      internals.push_back({c, -1, name, TraceRole::kOther});
      continue;
    }
    const std::string group_key = n.element + "/" + n.quantity;
    auto it = index.find(group_key);
    if (it == index.end()) {
      index[group_key] = out.size();
      out.push_back(SignalGroup{SafeId(n.element + "_" + n.quantity),
                                n.element + " " + n.quantity,
                                ChannelUnit(rec, c, units),
                                {}});
      it = index.find(group_key);
    }
    const TraceRole role = n.role == "r"   ? TraceRole::kReference
                           : n.role == "y" ? TraceRole::kMeasured
                           : n.role == "x" ? TraceRole::kTrue
                                           : TraceRole::kOther;
    const char* label = n.role == "r"   ? "reference"
                        : n.role == "y" ? "measured"
                        : n.role == "x" ? "true"
                                        : nullptr;
    out[it->second].traces.push_back({c, -1, label ? label : name, role});
  }
  AddByUnit(rec, units, "commands", "commands", commands, &out);
  AddByUnit(rec, units, "disturbances", "disturbances", disturbances, &out);
  const std::vector<SignalGroup> families = ControllerGroups(rec, units, internals);
  out.insert(out.end(), families.begin(), families.end());
  ShortenCommandLabels(rec, &out);
  return out;
}

}  // namespace lb
