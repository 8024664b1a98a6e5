#pragma once
// A study (`bubbly study STUDY.toml`, docs/study.md): one base scene, overrides given to every
// point, and sweeps whose products are the points. Every point's scene is resolved and built by
// the ordinary scene path before anything runs, so a bad point is an input error (exit 2), not a
// failure found hours later. Also here, because they define the table and not how the runs are
// scheduled: what a finished point left in its folder, its errors against the reference at the
// compare times, and the CSV. Running the points (processes, ranks) is the front end's.
#include <cstddef>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "framework/registry.hpp"

namespace bubbly {

/// One point: the base scene with the study's `set`, then the point's own settings.
struct StudyPoint {
  std::string id;                      ///< "0000", "0001", ..., or "reference"
  std::string dir;                     ///< its run's folder, relative to the study's output
  std::vector<std::string> settings;   ///< its own "table.key=value" (TOML values), from a sweep
  std::vector<std::string> overrides;  ///< every --set of its run: the study's, then its own
  std::string scene_text;              ///< scene.toml as its run writes it
  std::vector<std::string> values;     ///< the study's columns, resolved in its scene
  std::vector<double> times;           ///< its snapshot times
  int threads = 1;                     ///< cores its run takes (the scene's `threads`)
};

struct Study {
  std::string file;        ///< the study file, as given
  std::string name;        ///< `name`, or the file's stem
  std::string scene_file;  ///< the base scene, relative to the working directory
  std::vector<std::string> set;
  std::vector<double> compare_times;
  std::vector<std::string> fields;
  /// Keys shown per point: every swept key in order of first appearance, and the integrator
  /// where the scenes have one (the plot's markers).
  std::vector<std::string> columns;
  /// The sweeps' points (duplicates dropped), then the named reference if there is one.
  std::vector<StudyPoint> points;
  std::size_t reference = 0;  ///< index into points
  bool named_reference = false;
  std::size_t duplicates = 0;   ///< sweep points equal to an earlier one, not run twice
  double point_timeout = 0.0;   ///< s; 0: none
  double pressure_scale = 1.0;  ///< p_initial - p_ambient of the reference

  /// Reads and validates `file` (SceneError naming the study file and key: exit 2).
  static Study load(const std::string& file, const Registry& registry);
  bool compares() const { return !compare_times.empty() && !fields.empty(); }
};

/// How a point's run ended, from its folder.
struct PointResult {
  std::string status = "failed";  ///< "ok" or "failed"
  std::string failure;            ///< why, when failed
  double wall_seconds = 0.0;      ///< the run's own time loop; the process's when it has none
  long steps = -1;                ///< -1: unknown (the run left no summary)
  double t_reached = -1.0;
  long particles = -1;
  std::vector<std::pair<std::string, double>> counters;  ///< summary.json "counters"
  bool reused = false;  ///< finished by an earlier invocation of the study
  bool ok() const { return status == "ok"; }
};

/// The result a finished run left in `dir` when it is this point's (its scene.toml is the
/// point's scene), or nothing: then the point is to be run.
std::optional<PointResult> finished_point(const StudyPoint& point, const std::string& dir);

/// How a run that has just ended went: its summary.json when it wrote one, else `abnormal`
/// (a crash, a time-out, an exit without a summary). Written to `dir`/point.json so that a
/// resumed study does not redo it.
PointResult record_point(const std::string& dir, double elapsed, const std::string& abnormal);

/// One snapshot of a 1D run: positions, masses and the compared fields, sorted by x.
struct Profile {
  double time = 0.0;
  std::vector<double> x, m;
  std::vector<std::pair<std::string, std::vector<double>>> fields;
  const std::vector<double>& field(const std::string& name) const;
};

/// The snapshot of the run in `dir` at time t (within 1e-9 relative), or nothing.
std::optional<Profile> read_profile(const std::string& dir, double t,
                                    const std::vector<std::string>& fields);

struct ErrorNorms {
  double l1 = 0.0, linf = 0.0;
};

/// |point - reference| of `field`, the reference interpolated linearly in x onto the point's
/// particles (held at its end values beyond them): L1 the mass-weighted mean over the point's
/// particles, L-infinity the largest, both divided by `scale`.
ErrorNorms profile_error(const Profile& point, const Profile& reference, const std::string& field,
                         double scale);

/// The scale errors of `field` are relative to: the pressure jump for p, else the largest
/// |value| of the reference (1 where that is 0).
double error_scale(const Study& study, const std::string& field, const Profile& reference);

/// A row of the table: a point's result and, when it and the reference ran, its errors
/// (field-major: fields[0] at every compare time, then fields[1], ...).
struct StudyRow {
  std::size_t point = 0;
  PointResult result;
  std::vector<ErrorNorms> errors;
};

/// The reference's profiles at the compare times, for the rows; empty when it failed.
std::vector<Profile> reference_profiles(const Study& study, const std::string& out_dir,
                                        const PointResult& reference);
StudyRow study_row(const Study& study, std::size_t point, const PointResult& result,
                   const std::string& out_dir, const std::vector<Profile>& reference);

/// study.csv: one row per point, in point order, failed points included.
std::string study_csv(const Study& study, const std::vector<StudyRow>& rows);
/// The name of an error column, e.g. "L1_p@1e-05".
std::string error_column(const std::string& norm, const std::string& field, double t);

// Text forms for moving results between processes (MPI ranks).
std::string to_json(const StudyRow& row);
StudyRow row_from_json(const std::string& text);
std::string to_json(const std::vector<Profile>& profiles);
std::vector<Profile> profiles_from_json(const std::string& text);

/// A TOML value written as TOML (strings quoted, reals with a point or exponent), so that a
/// setting read from a study file reads back as the same value through --set.
std::string toml_value_text(const toml::node& value);

}  // namespace bubbly
