#pragma once
/// @file
/// DIR/view.html: one self-contained page (three.js inlined, no network) that replays a run in
/// 3D: the robot drawn from its collision shapes (meshes as their bounding boxes), executed in
/// solid green and, where run.csv has prior_q_<joint> columns (optimized and rho modes), the MP
/// prediction as a red wireframe (the paper's Fig. 6); the scene's objects at their per-step
/// poses; play, pause, speed and a time scrubber; under it a timeline of the risk, the skill
/// activations and the active reaction with a cursor bound to the scrubber.
/// The page's code is src/view/web (replay.html, replay.js, replay.css); three.js comes from the
/// npm package pinned in src/view/web/package-lock.json, installed into the build tree.

#include <string>

namespace rhomp::scenario {
struct Scenario;
}

namespace rhomp::view {

struct ReplayPageInfo {
  std::string path;     ///< DIR/view.html
  int steps = 0;        ///< rows of run.csv
  int frames = 0;       ///< frames embedded (at most ~25 per second of run time)
  int robot_parts = 0;  ///< collision shapes of the robot drawn
  int objects = 0;      ///< environment objects drawn
  bool has_prior = false;
  double seconds = 0.0; ///< wall time to write the page
};

/// Reads DIR/summary.json and DIR/run.csv, loads the scenario named by summary.json's
/// scenario_file, and writes DIR/view.html. Throws InputError naming the path for a missing or
/// malformed run.csv or summary.json, and if three.js is not where the build put it.
ReplayPageInfo writeReplayPage(const std::string& run_dir);

/// The same with the scenario the run used (no reload).
ReplayPageInfo writeReplayPage(const std::string& run_dir, const scenario::Scenario& scenario);

/// For the end of a run: writeReplayPage, and any failure a warning on stderr; true if written.
bool writeReplayPageOrWarn(const std::string& run_dir, const scenario::Scenario& scenario) noexcept;

}  // namespace rhomp::view
