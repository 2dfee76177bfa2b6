#pragma once
/// The steps of RunStudy (bench/study/study.h), each file one part: reading the study
/// (study_file.cc), the metrics (study_metrics.cc), obtaining the controllers through the tuner
/// table (study_tuning.cc), table.md and table.csv (study_table.cc), plots and study.json
/// (study_report.cc).

#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "bench/run/runner.h"
#include "bench/scenario/scenario.h"
#include "bench/study/study.h"
#include "bench/tune/tuned_controller.h"

namespace lb {

/// The shortest text that reads back as `v` (a TOML number): axis labels and overrides.
std::string StudyNumber(double v);
/// `p` relative to `base_dir` (unless absolute or empty).
std::string ResolveStudyPath(const std::string& base_dir, const std::string& p);
/// Last part of a normalised key path ("model.params.load_inertia_scale" -> its last part).
std::string LastPart(const std::string& normalized);

/// One grid point.
struct Condition {
  std::string id;
  std::vector<std::string> labels;
  std::vector<double> values;
  std::vector<std::string> overrides;  ///< normalized key=value, one per axis.
};
/// The grid of the study's axes, first axis slowest ("base" without axes).
std::vector<Condition> GridOf(const Study& study);

/// What obtaining one controller produced.
struct StudyTuned {
  bool ok = false;
  std::string error;            ///< Why tuning failed.
  TunedController tuned;        ///< The controller (written as controller.toml).
  std::string summary;          ///< One line for the terminal and table.md.
  nlohmann::ordered_json json;  ///< tune.json
};

/// A `tune = "given"` controller: the file's [controller] table read strictly and installed on
/// `base`. Throws ConfigError at `where` (the study key).
StudyTuned GivenController(const StudyController& c, const Scenario& base,
                           const std::string& where);
/// A tuned controller: the table's tuner on the nominal `base`, or on the scenario its
/// `scenario` setting names (loaded with the model overrides of `overrides`, so a plant variant
/// is identified as it is controlled); the result installs on `base`. A ConfigError is the
/// result's `error`.
StudyTuned TuneStudyController(const StudyController& c, const Scenario& base,
                               const std::vector<std::string>& overrides,
                               const std::function<void(const std::string&)>& say);
/// How `c` was obtained, for table.md ("`tune pid`, rule zn, on the base (options)").
std::string HowObtained(const StudyController& c);

/// One grid point × controller run.
struct StudyRun {
  size_t condition = 0, controller = 0;
  Scenario scenario;
  std::string folder;  ///< Relative to the study's output folder.
  RunResult result;
  StudyMetrics metrics;
  std::string error;      ///< Why the run could not run or be evaluated; "" = it ran.
  bool internal = false;  ///< `error` is not a ConfigError: a bug (exit 3).
};

/// table.md: the chapter's layout and the controllers.
std::string StudyTableMd(const Study& study, const std::vector<Condition>& points,
                         const std::vector<StudyRow>& rows, const std::vector<StudyTuned>& tuned,
                         const std::string& unit, const std::string& base_name);
/// table.csv: one row per run.
std::string StudyTableCsv(const Study& study, const std::vector<StudyRow>& rows);

/// One comparison plot per condition in `dir`/plots (the runs of `job_of[condition][controller]`,
/// -1 = not run); returns the last plot error, "" if none.
std::string WriteStudyPlots(const Study& study, const std::vector<Condition>& points,
                            const std::vector<StudyRun>& runs,
                            const std::vector<std::vector<int>>& job_of, const std::string& unit,
                            const std::string& dir,
                            const std::function<void(const std::string&)>& say);
/// study.json: the study, its controllers and every run's numbers.
nlohmann::ordered_json StudyJson(const Study& study, const StudyOptions& options,
                                 const StudyResult& result, const std::vector<StudyRun>& runs,
                                 const std::vector<std::vector<int>>& job_of,
                                 const std::vector<StudyTuned>& tuned, const std::string& unit,
                                 const std::string& plot_error);

}  // namespace lb
