#pragma once
/// Output folders that hold one run only (README "Output folders"): a command builds its
/// output beside the target, in `<target>.partial-<pid>`, and replaces the target with it when
/// everything is written — the rule WriteFileAtomically follows for files, for folders. An
/// interrupted command leaves the previous complete result (or nothing) and, at worst, its
/// `.partial-<pid>` folder, which the next command on the same target removes.

#include <fmt/format.h>
#include <fcntl.h>
#include <signal.h>
#include <stdio.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <system_error>
#include <vector>

namespace lb {

namespace staged_output_detail {

namespace fs = std::filesystem;

/// `to` replaced by `from` as a whole (a file or a folder): both names exchanged atomically
/// (renameat2 RENAME_EXCHANGE) and the old entry, now at `from`, removed; where the file
/// system cannot exchange, the old entry is renamed aside first. `to` need not exist.
inline void Replace(const fs::path& from, const fs::path& to) {
  std::error_code ec;
  if (!fs::exists(fs::symlink_status(to, ec))) {
    fs::rename(from, to);
    return;
  }
  if (renameat2(AT_FDCWD, from.c_str(), AT_FDCWD, to.c_str(), RENAME_EXCHANGE) == 0) {
    fs::remove_all(from);
    return;
  }
  if (errno != EINVAL && errno != ENOSYS && errno != ENOTSUP) {
    throw fs::filesystem_error("cannot replace", to, from,
                               std::error_code(errno, std::generic_category()));
  }
  const fs::path old = to.string() + fmt::format(".old-{}", getpid());
  fs::remove_all(old);
  fs::rename(to, old);
  fs::rename(from, to);
  fs::remove_all(old);
}

/// The pid of a leftover `<name>.partial-<pid>` or `<name>.old-<pid>` entry, 0 if `entry` is
/// not one.
inline pid_t LeftoverPid(const std::string& entry, const std::string& name) {
  for (const char* tag : {".partial-", ".old-"}) {
    const std::string prefix = name + tag;
    if (entry.size() <= prefix.size() || entry.compare(0, prefix.size(), prefix) != 0) continue;
    const std::string digits = entry.substr(prefix.size());
    if (digits.find_first_not_of("0123456789") != std::string::npos) return 0;
    return static_cast<pid_t>(std::strtol(digits.c_str(), nullptr, 10));
  }
  return 0;
}

/// Whether the process `pid` still runs: it exists and is not a zombie (a process that ended
/// and was not yet reaped writes nothing more).
inline bool Runs(pid_t pid) {
  if (kill(pid, 0) != 0 && errno == ESRCH) return false;
  FILE* f = std::fopen(fmt::format("/proc/{}/stat", pid).c_str(), "r");
  if (!f) return true;  // exists, but cannot be inspected: assume it runs
  char state = 0;
  const int n = std::fscanf(f, "%*d (%*[^)]) %c", &state);
  std::fclose(f);
  return !(n == 1 && (state == 'Z' || state == 'X'));
}

}  // namespace staged_output_detail

/// A stage for one output folder `target`:
///
///   StagedOutput stage(out + "/" + name);       // out/<name>.partial-<pid>/, empty
///   ... write everything under stage.dir() ...
///   stage.Commit();                             // out/<name>/ is now this run's, as a whole
///
/// Not committed (an exception left the output incomplete), the stage is removed and the
/// target stays as it was.
class StagedOutput {
 public:
  /// Creates the empty stage beside `target` (and `target`'s parent, removed again if it was
  /// created here and the stage is not committed), after removing the
  /// leftovers of interrupted commands on the same target (`.partial-<pid>` and `.old-<pid>`
  /// entries whose process no longer runs).
  explicit StagedOutput(const std::filesystem::path& target) : target_(target) {
    namespace fs = std::filesystem;
    const fs::path parent = target_.has_parent_path() ? target_.parent_path() : fs::path(".");
    // The folders created here, removed again (when empty) if the stage is not committed.
    for (fs::path p = parent; !p.empty() && !fs::exists(p); p = p.parent_path()) {
      created_.push_back(p);
      if (p == p.parent_path()) break;
    }
    fs::create_directories(parent);
    const std::string name = target_.filename().string();
    for (const fs::directory_entry& e : fs::directory_iterator(parent)) {
      const pid_t pid = staged_output_detail::LeftoverPid(e.path().filename().string(), name);
      if (pid > 0 && pid != getpid() && !staged_output_detail::Runs(pid)) {
        fs::remove_all(e.path());
      }
    }
    stage_ = target_.string() + fmt::format(".partial-{}", getpid());
    fs::remove_all(stage_);
    fs::create_directory(stage_);
  }
  StagedOutput(const StagedOutput&) = delete;
  StagedOutput& operator=(const StagedOutput&) = delete;
  ~StagedOutput() {
    if (committed_) return;
    std::error_code ec;
    std::filesystem::remove_all(stage_, ec);
    for (const std::filesystem::path& p : created_) std::filesystem::remove(p, ec);  // if empty
  }

  /// Where the output is written until Commit().
  const std::filesystem::path& dir() const { return stage_; }
  /// The folder the output replaces.
  const std::filesystem::path& target() const { return target_; }
  /// `text` with every mention of the stage replaced by the target: paths written into files
  /// and printed lines name where the output will be, not where it was built.
  std::string Final(std::string text) const {
    const std::string from = stage_.string(), to = target_.string();
    for (size_t at = text.find(from); at != std::string::npos; at = text.find(from, at)) {
      text.replace(at, from.size(), to);
      at += to.size();
    }
    return text;
  }

  /// The stage replaces the target as a whole (nothing of the old target remains).
  void Commit() {
    staged_output_detail::Replace(stage_, target_);
    committed_ = true;
  }

  /// The stage's entries replace the target's entries of the same names, each as a whole;
  /// the target's other entries stay. The entries named in `derived` (files that describe the
  /// others, e.g. parity.md) are first removed from the target, then the other entries are
  /// replaced, then the stage's `derived` entries moved in: at no moment does a `derived`
  /// entry sit beside entries it does not describe.
  void CommitEntries(const std::vector<std::string>& derived) {
    namespace fs = std::filesystem;
    fs::create_directories(target_);
    const auto is_derived = [&](const std::string& name) {
      for (const std::string& d : derived) {
        if (d == name) return true;
      }
      return false;
    };
    for (const std::string& d : derived) fs::remove_all(target_ / d);
    std::vector<std::string> names;
    for (const fs::directory_entry& e : fs::directory_iterator(stage_)) {
      names.push_back(e.path().filename().string());
    }
    for (int pass = 0; pass < 2; ++pass) {
      for (const std::string& n : names) {
        if (is_derived(n) == (pass == 1)) staged_output_detail::Replace(stage_ / n, target_ / n);
      }
    }
    fs::remove_all(stage_);
    committed_ = true;
  }

 private:
  std::filesystem::path target_, stage_;
  std::vector<std::filesystem::path> created_;  ///< Parents created, innermost first.
  bool committed_ = false;
};

}  // namespace lb
