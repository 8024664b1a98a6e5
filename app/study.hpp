#pragma once
// bubbly study STUDY.toml: a sweep of scene keys, one run per point, a table and a plot
// (docs/study.md).
#include <string>

namespace bubbly {

struct StudyOptions {
  std::string file, out_dir;
  int jobs = 0;  ///< 0: the cores of this host shared among its ranks
  bool plot = true, quiet = false;
};

/// The exit code: 0 the table is written (failed points included), 2 a bad study or scene
/// (nothing run), 3 the reference failed (no errors), 1 anything else.
int run_study(const StudyOptions& options);

}  // namespace bubbly
