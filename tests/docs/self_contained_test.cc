// The project stands on its own: no tracked text file (READMEs, source and test comments, CMake,
// scenarios, studies, scripts) points at notes or papers outside the clone — a sibling notes
// folder, the design notes by file name, machine paths, the source papers by file name or by
// bare number and chapter, or line numbers of a private copy. The sources are cited by author,
// title and venue in the README's References section and by author and year elsewhere.
//
// The patterns are assembled from pieces so that this file does not match them itself.

#include <algorithm>
#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

namespace lb {
namespace {

namespace fs = std::filesystem;

/// A forbidden reference: what it matches and why it is forbidden.
struct Forbidden {
  std::string pattern;
  std::string why;
};

const std::vector<Forbidden>& ForbiddenReferences() {
  static const std::vector<Forbidden> list = {
      {"shared" "/", "a path into a notes or papers folder outside the clone"},
      {"seed[- ]" "notes", "the design notes by name"},
      {"(engines|metrics|architecture)" "\\.md", "a design note by file name"},
      {"_[0-9a-f]{16}\\." "txt", "a source paper by file name"},
      {"/wo" "rk/", "a machine path"},
      {"seed" " (lines? )?[0-9]", "a paper or line number of a private copy"},
      {"\\b00[013]" " (Sec|ch|eqs?|Table)\\b", "a paper by bare number; cite author and year"},
  };
  return list;
}

/// Folders that are not part of the project's text: version control, build trees (any folder
/// with a CMakeCache.txt), run output.
bool Skipped(const fs::path& dir) {
  const std::string name = dir.filename().string();
  return name == ".git" || name == "out" || name == "node_modules" ||
         fs::exists(dir / "CMakeCache.txt");
}

/// A file with a NUL byte in its first 8 KiB is binary (images, videos) and is not scanned.
bool IsText(const std::string& content) {
  return content.substr(0, 8192).find('\0') == std::string::npos;
}

struct Hit {
  std::string where;  // path:line
  std::string line;
  std::string why;
};

/// Every line of `content` matching a forbidden reference, named `label:line`.
std::vector<Hit> FindForbidden(const std::string& label, const std::string& content) {
  std::vector<std::regex> res;
  for (const Forbidden& f : ForbiddenReferences()) {
    res.emplace_back(f.pattern, std::regex::ECMAScript | std::regex::icase);
  }
  std::vector<Hit> hits;
  std::istringstream in(content);
  std::string line;
  for (int n = 1; std::getline(in, line); ++n) {
    for (std::size_t i = 0; i < res.size(); ++i) {
      if (std::regex_search(line, res[i])) {
        hits.push_back({label + ":" + std::to_string(n), line, ForbiddenReferences()[i].why});
      }
    }
  }
  return hits;
}

std::vector<fs::path> ProjectFiles(const fs::path& root) {
  std::vector<fs::path> files;
  for (auto it = fs::recursive_directory_iterator(root); it != fs::recursive_directory_iterator();
       ++it) {
    if (it->is_directory() && Skipped(it->path())) {
      it.disable_recursion_pending();
    } else if (it->is_regular_file() && it->path().filename() != ".git") {  // a worktree's link
      files.push_back(it->path());
    }
  }
  std::sort(files.begin(), files.end());
  return files;
}

TEST_CASE("docs: the patterns catch what they are meant to catch", "[docs]") {
  // Each of these is a reference a reader of the clone cannot follow.
  const std::vector<std::string> bad = {
      std::string("see ../shared") + "/notes/x for the derivation",
      std::string("as corrected in seed") + "-notes (entry 1)",
      std::string("the figure of engines") + ".md",
      std::string("the metrics") + ".md tube",
      std::string("rule 3 of architecture") + ".md",
      std::string("paper 001_35ea7c096c4af53b") + ".txt",
      std::string("/wor") + "k/main/bench",
      std::string("Seed") + " 0" + "01 ch. 8",
      std::string("(seed") + " lines 3443-3444)",
      std::string("the 00") + "0 Sec. 5 plant",
      std::string("Table 5 of 00") + "1 ch. 8",
      std::string("00") + "0 eq. (4)",
  };
  for (const std::string& s : bad) {
    INFO(s);
    CHECK(FindForbidden("x", s).size() >= 1);
  }
  // And these are ordinary text the project uses.
  const std::vector<std::string> good = {
      "seed = 1                         # every noise stream derives from it",
      "noise streams restart from their seeds",
      "Lee (2008), Sec. 5; the NCTF chapter (Yakub et al. 2012), Table 5",
      "step = 0.001", "a 10,000-count encoder", "lb_add_test(docs_test)",
      "shared code outside the engine seam",
  };
  for (const std::string& s : good) {
    INFO(s);
    CHECK(FindForbidden("x", s).empty());
  }
}

TEST_CASE("docs: no project file points outside the clone", "[docs]") {
  const fs::path root = LB_SOURCE_DIR;
  REQUIRE(fs::exists(root / "README.md"));
  const std::vector<fs::path> files = ProjectFiles(root);
  // The tree is really scanned: the top README, a folder README, a source file, a scenario.
  const auto has = [&](const char* rel) {
    return std::find(files.begin(), files.end(), root / rel) != files.end();
  };
  CHECK(has("README.md"));
  CHECK(has("controllers/tdc/README.md"));
  CHECK(has("bench/tune/pid_rules.cc"));
  CHECK(has("bench/scenarios/scara_tdc_step.toml"));

  std::vector<Hit> hits;
  for (const fs::path& p : files) {
    std::ifstream in(p, std::ios::binary);
    const std::string content((std::istreambuf_iterator<char>(in)),
                              std::istreambuf_iterator<char>());
    if (!IsText(content)) continue;
    const std::vector<Hit> h = FindForbidden(fs::relative(p, root).string(), content);
    hits.insert(hits.end(), h.begin(), h.end());
  }
  for (const Hit& h : hits) {
    UNSCOPED_INFO(h.where << ": " << h.why << ": " << h.line);
  }
  CHECK(hits.empty());
}

}  // namespace
}  // namespace lb
