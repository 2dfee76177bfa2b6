#include "bench/cluster/plan.h"

#include <fcntl.h>
#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <stdexcept>

#include "bench/core/error.h"
#include "bench/core/version.h"
#include "bench/run/golden.h"

namespace lb {

namespace fs = std::filesystem;

size_t Plan::ShardCount() const {
  const size_t t = static_cast<size_t>(std::max(1, slurm.tasks_per_job));
  return (item_count + t - 1) / t;
}

std::pair<size_t, size_t> Plan::ShardItems(size_t index) const {
  const size_t t = static_cast<size_t>(std::max(1, slurm.tasks_per_job));
  return {std::min(item_count, index * t), std::min(item_count, index * t + t)};
}

std::string Plan::ShardFile(size_t index) const {
  return fmt::format("{}/shards/{}.rows", folder, index);
}

namespace {

std::string ReadAll(const std::string& path, bool* ok) {
  std::ifstream in(path, std::ios::binary);
  *ok = static_cast<bool>(in);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace

std::string FileHash(const std::string& path, const std::string& what) {
  bool ok = false;
  const std::string bytes = ReadAll(path, &ok);
  if (!ok) throw ConfigError(fmt::format("{}: cannot read {}", path, what));
  return Fnv1a64Hex(bytes);
}

std::string PlanText(const Plan& p) {
  nlohmann::ordered_json j;
  j["plan_format"] = kPlanFormat;
  j["loopbench_version"] = p.version;
  j["kind"] = p.kind;
  j["name"] = p.name;
  j["input_file"] = p.input_file;
  j["input_hash"] = p.input_hash;
  j["overrides"] = p.overrides;
  j["folder"] = p.folder;
  j["binary"] = p.binary;
  j["working_directory"] = p.working_directory;
  j["slurm"] = {{"partition", p.slurm.partition},
                {"time_limit", p.slurm.time_limit},
                {"tasks_per_job", p.slurm.tasks_per_job},
                {"cpus_per_task", p.slurm.cpus_per_task}};
  j["items"] = p.item_count;
  j["shards"] = p.ShardCount();
  j["body"] = p.body;
  return j.dump(2) + "\n";
}

void WriteFileDurably(const std::string& path, const std::string& text) {
  const fs::path target(path);
  const fs::path dir = target.has_parent_path() ? target.parent_path() : fs::path(".");
  const std::string tmp =
      (dir / fmt::format(".{}.tmp-{}", target.filename().string(), getpid())).string();
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw ConfigError(fmt::format("{}: cannot write: {}", tmp, std::strerror(errno)));
  size_t done = 0;
  bool ok = true;
  while (done < text.size()) {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      ok = false;
      break;
    }
    done += static_cast<size_t>(n);
  }
  const int saved = errno;
  ok = ok && ::fsync(fd) == 0;
  ok = (::close(fd) == 0) && ok;
  if (!ok) {
    ::unlink(tmp.c_str());
    throw ConfigError(fmt::format("{}: write failed ({}; disk full?)", path,
                                  std::strerror(saved ? saved : errno)));
  }
  if (::rename(tmp.c_str(), path.c_str()) != 0) {
    const int e = errno;
    ::unlink(tmp.c_str());
    throw ConfigError(fmt::format("{}: cannot rename {} to it: {}", path, tmp, std::strerror(e)));
  }
  const int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dfd >= 0) {
    ::fsync(dfd);  // the rename itself on the disk
    ::close(dfd);
  }
}

void WritePlan(Plan* plan, const std::string& path) {
  plan->path = path;
  const std::string text = PlanText(*plan);
  WriteFileDurably(path, text);
  plan->text_hash = Fnv1a64Hex(text);
}

std::string PlanPath(const std::string& folder_or_plan) {
  std::error_code ec;
  if (fs::is_directory(folder_or_plan, ec))
    return (fs::path(folder_or_plan) / "plan.json").string();
  return folder_or_plan;
}

Plan ReadPlan(const std::string& path_in) {
  const std::string path = fs::absolute(path_in).lexically_normal().string();
  bool ok = false;
  const std::string text = ReadAll(path, &ok);
  if (!ok) {
    throw ConfigError(
        fmt::format("{}: cannot read the plan (no such file: a plan is written by "
                    "`loopbench sweep|study ... --backend slurm` as "
                    "<folder>/plan.json)",
                    path));
  }
  nlohmann::ordered_json j;
  try {
    j = nlohmann::ordered_json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    throw ConfigError(fmt::format("{}: not a loopbench plan (not JSON: {})", path, e.what()));
  }
  if (!j.is_object())
    throw ConfigError(fmt::format("{}: not a loopbench plan (not an object)", path));
  static const std::set<std::string> kKeys = {"plan_format", "loopbench_version",
                                              "kind",        "name",
                                              "input_file",  "input_hash",
                                              "overrides",   "folder",
                                              "binary",      "working_directory",
                                              "slurm",       "items",
                                              "shards",      "body"};
  for (const auto& [k, v] : j.items()) {
    if (!kKeys.count(k)) {
      throw ConfigError(
          fmt::format("{}: unknown key '{}' in the plan (format {})", path, k, kPlanFormat));
    }
  }
  Plan p;
  p.path = path;
  p.text_hash = Fnv1a64Hex(text);
  std::string key;
  try {
    key = "plan_format";
    const int format = j.at(key).get<int>();
    if (format != kPlanFormat) {
      throw ConfigError(fmt::format(
          "{}: plan_format = {}, but this loopbench ({}) reads plan format {} only: write the "
          "plan again with this loopbench",
          path, format, LoopbenchVersion(), kPlanFormat));
    }
    key = "loopbench_version";
    p.version = j.at(key).get<std::string>();
    if (p.version != LoopbenchVersion()) {
      throw ConfigError(fmt::format(
          "{}: loopbench_version = \"{}\": the plan was written by another loopbench than this "
          "one ({}); its items must run with the same build (version and git commit): run "
          "that loopbench, or write the plan again with this one",
          path, p.version, LoopbenchVersion()));
    }
    for (const char* k :
         {"kind", "name", "input_file", "input_hash", "folder", "binary", "working_directory"}) {
      key = k;
      j.at(key).get<std::string>();
    }
    p.kind = j.at("kind").get<std::string>();
    p.name = j.at("name").get<std::string>();
    p.input_file = j.at("input_file").get<std::string>();
    p.input_hash = j.at("input_hash").get<std::string>();
    p.folder = j.at("folder").get<std::string>();
    p.binary = j.at("binary").get<std::string>();
    p.working_directory = j.at("working_directory").get<std::string>();
    key = "overrides";
    p.overrides = j.at(key).get<std::vector<std::string>>();
    key = "slurm";
    const nlohmann::ordered_json& s = j.at(key);
    for (const auto& [k, v] : s.items()) {
      if (k != "partition" && k != "time_limit" && k != "tasks_per_job" && k != "cpus_per_task") {
        throw ConfigError(fmt::format("{}: unknown key 'slurm.{}' in the plan", path, k));
      }
    }
    key = "slurm.partition";
    p.slurm.partition = s.at("partition").get<std::string>();
    key = "slurm.time_limit";
    p.slurm.time_limit = s.at("time_limit").get<std::string>();
    key = "slurm.tasks_per_job";
    p.slurm.tasks_per_job = s.at("tasks_per_job").get<int>();
    key = "slurm.cpus_per_task";
    p.slurm.cpus_per_task = s.at("cpus_per_task").get<int>();
    if (p.slurm.tasks_per_job < 1 || p.slurm.cpus_per_task < 1) {
      throw ConfigError(
          fmt::format("{}: slurm.tasks_per_job and slurm.cpus_per_task must be >= 1", path));
    }
    key = "items";
    p.item_count = j.at(key).get<size_t>();
    key = "shards";
    const size_t shards = j.at(key).get<size_t>();
    if (shards != p.ShardCount()) {
      throw ConfigError(fmt::format("{}: shards = {}, but {} items in tasks of {} make {}", path,
                                    shards, p.item_count, p.slurm.tasks_per_job, p.ShardCount()));
    }
    key = "body";
    if (!j.at(key).is_object())
      throw ConfigError(fmt::format("{}: body: expected an object", path));
    p.body = j.at(key);
  } catch (const nlohmann::json::exception& e) {
    throw ConfigError(
        fmt::format("{}: key '{}': missing or of the wrong type ({})", path, key, e.what()));
  }
  // The items were planned from the input as it was: it must not have changed since.
  bool readable = false;
  const std::string input = ReadAll(p.input_file, &readable);
  if (!readable) {
    throw ConfigError(
        fmt::format("{}: input_file {} cannot be read (moved or deleted since the "
                    "plan was written)",
                    path, p.input_file));
  }
  const std::string hash = Fnv1a64Hex(input);
  if (hash != p.input_hash) {
    throw ConfigError(fmt::format(
        "{}: input_hash = {}, but {} now hashes to {}: the file was edited after the plan was "
        "written, so its items are not those planned; write the plan again (run the same "
        "command) or restore the file",
        path, p.input_hash, p.input_file, hash));
  }
  return p;
}

void WriteShard(const Plan& plan, size_t index, const std::vector<std::string>& rows) {
  const auto [first, last] = plan.ShardItems(index);
  if (rows.size() != last - first) {
    throw std::logic_error(
        fmt::format("shard {}: {} rows for {} items", index, rows.size(), last - first));
  }
  nlohmann::ordered_json header = {{"loopbench_shard", index},
                                   {"plan", plan.text_hash},
                                   {"first_item", first},
                                   {"items", last - first}};
  std::string text = header.dump() + "\n";
  for (size_t k = 0; k < rows.size(); ++k) {
    const nlohmann::ordered_json line = {{"item", first + k}, {"row", rows[k]}};
    text += line.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace) + "\n";
  }
  fs::create_directories(fs::path(plan.ShardFile(index)).parent_path());
  WriteFileDurably(plan.ShardFile(index), text);
}

std::vector<std::string> ReadShard(const Plan& plan, size_t index) {
  const std::string file = plan.ShardFile(index);
  const auto [first, last] = plan.ShardItems(index);
  std::ifstream in(file, std::ios::binary);
  if (!in) throw ConfigError(fmt::format("{}: cannot read the shard", file));
  std::string line;
  std::vector<std::string> rows;
  size_t line_number = 0;
  try {
    std::getline(in, line);
    ++line_number;
    const nlohmann::json h = nlohmann::json::parse(line);
    if (h.at("loopbench_shard").get<size_t>() != index ||
        h.at("plan").get<std::string>() != plan.text_hash ||
        h.at("first_item").get<size_t>() != first || h.at("items").get<size_t>() != last - first) {
      throw ConfigError(fmt::format(
          "{}: not shard {} of {} (its header: {}): a shard of an earlier plan in this folder? "
          "remove it and resubmit (loopbench collect {} --resume)",
          file, index, plan.path, line, plan.folder));
    }
    while (std::getline(in, line)) {
      ++line_number;
      const nlohmann::json r = nlohmann::json::parse(line);
      if (r.at("item").get<size_t>() != first + rows.size()) {
        throw ConfigError(fmt::format("{}: item {} where item {} was expected", file,
                                      r.at("item").get<size_t>(), first + rows.size()));
      }
      rows.push_back(r.at("row").get<std::string>());
    }
  } catch (const nlohmann::json::exception& e) {
    // The reader's message quotes the line read so far (a row can be kilobytes): name the line
    // and the byte instead.
    const nlohmann::json::parse_error* pe = dynamic_cast<const nlohmann::json::parse_error*>(&e);
    throw ConfigError(fmt::format(
        "{}: damaged, not a shard file: line {} ({} bytes) is not a complete JSON record{}; "
        "delete the file and rerun the shard (loopbench collect {} --resume)",
        file, line_number, line.size(),
        pe ? fmt::format(" (it breaks at byte {})", pe->byte) : std::string(), plan.folder));
  }
  if (rows.size() != last - first) {
    throw ConfigError(
        fmt::format("{}: {} rows, the shard has {} items", file, rows.size(), last - first));
  }
  return rows;
}

std::vector<size_t> MissingShards(const Plan& plan) {
  std::vector<size_t> missing;
  std::error_code ec;
  for (size_t i = 0; i < plan.ShardCount(); ++i) {
    if (!fs::is_regular_file(plan.ShardFile(i), ec)) missing.push_back(i);
  }
  return missing;
}

std::string ArrayList(const std::vector<size_t>& indices) {
  std::string out;
  for (size_t k = 0; k < indices.size();) {
    size_t e = k;
    while (e + 1 < indices.size() && indices[e + 1] == indices[e] + 1) ++e;
    out += (out.empty() ? "" : ",") +
           (e == k ? fmt::format("{}", indices[k]) : fmt::format("{}-{}", indices[k], indices[e]));
    k = e + 1;
  }
  return out;
}

}  // namespace lb
