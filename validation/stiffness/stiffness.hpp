#pragma once
/// @file
/// ODE stiffness experiments (`rhomp validate stiffness`): the integrators of solvers/ode against
/// the CTRNN of eq. 4-10 and the MP attractors, over a grid of tau and kappa.
///
/// Systems:
///  - neuron: one neuron of eq. 4 from rest (the stable fixed point without stimulus), stimulus
///    s = +S for 5 s (switches on), then s = -S for 5 s (switches off); grid tau x kappa x S;
///  - network: the skill network under one skill (replay.hpp subNetwork, default: the skill with
///    the most neurons among those driving only MPs), its inputs replayed from the scenario's run;
///  - hierarchy: every neuron and attractor state of the scenario, inputs replayed likewise.
/// The replayed inputs are recorded once from the scenario's reactive kinematic run (replay.hpp).
/// Every cell is integrated with explicit Euler and RK4 at the control step dt (one step per dt),
/// CVODE BDF and CVODE Adams at each relative tolerance of the study (absolute = relative / 100),
/// and compared at every control step with a reference at relative 1e-10, absolute 1e-12: CVODE
/// BDF for the neuron; CVODE Adams for the replays (7 to 10 times faster there than BDF, whose dense
/// LU of the 90 x 90 Jacobian dominates), BDF where Adams fails, both compared at the scenario's cell.
///
/// Classification of a cell (status):
///  - failed: the integrator reported an error other than a non-finite state (a CVODE flag,
///    e.g. CV_TOO_MUCH_WORK when Adams' fixed-point iteration meets a stiff cell);
///  - diverged: a non-finite state, or max |y_i| beyond B = 10 (1 + max |y_ref|) (the true solution
///    stays within max |y_ref|), or still moving where the reference has settled: at the end of a
///    hold (neuron: each stimulus phase; replays: the run) the reference's last control-step
///    increment is below 1e-6 (1 + |y_ref|) but the integrator's exceeds 1e-3 (1 + |y_ref|) (an
///    oscillation or a slow growth about the fixed point);
///  - bounded: otherwise; `accurate` when the largest activation error is within the study's
///    activation tolerance (default 0.01).
/// Errors are max-norms over the state (error_max) and over the MP activations, for the neuron
/// f(u) (activation_error_max), maximized over the control steps.
///
/// Theory beside measurement: for the neuron, the linearized stability bound of Euler and RK4
/// at the fixed points the reference settles at (motion/neuron_stability.hpp): tau >= dt |F'(u*)| / r,
/// r = 2 or 2.785, against the measured boundary (the smallest tau of the grid from which every
/// larger tau stays bounded); for the replays, the same fixed-point bound over the stimulus ranges
/// and MP gains (hierarchyStepLimit), and the eigenvalues of the ODE Jacobian along the reference
/// (Eigen::EigenSolver on the analytic Jacobian): dt lambda inside the method's stability region
/// for every stable eigenvalue at every sampled step. The stiffness ratio max |Re lambda| /
/// min |Re lambda| over the stable eigenvalues, per sampled step, is reported as a distribution.
///
/// Outputs in `out`: study.json and units/ (the work units' results, for --resume and merge),
/// cells.csv (one row per cell and integrator), boundaries.csv (predicted and
/// measured explicit boundaries), spectrum.csv (eigenvalue statistics per step at the scenario's
/// own tau and kappa), spectrum_grid.csv (their distribution per replay cell), summary.json,
/// summary.md (the tables and the recommended integrator). Under `mpirun -np N` the replay cells
/// are dealt to the ranks as they ask (distributed/work_units.hpp), each rank computing one at a
/// time; cells.csv's `rank` says which.

#include <ostream>
#include <limits>
#include <string>
#include <vector>

namespace rhomp::validation {

struct StiffnessOptions {
  std::string scenario;                   ///< required
  std::string out;                        ///< default results/<scenario name>/stiffness
  std::string grid = "full";              ///< "full" or "small" (the test suite's)
  std::vector<std::string> systems = {"neuron", "network", "hierarchy"};
  std::string network_skill;              ///< empty: replay.hpp defaultNetworkSkill
  double duration = 0.0;                  ///< [s] of the replayed run; 0: the scenario's
  /// The integrators: euler and rk4 at one step per control step, the adaptive ones
  /// (cvode_bdf, cvode_adams, arkode_erk, arkode_dirk) at each of `tolerances`.
  std::vector<std::string> methods = {"euler", "rk4", "cvode_bdf", "cvode_adams", "arkode_erk", "arkode_dirk"};
  std::vector<double> tolerances = {1e-4, 1e-6};  ///< relative tolerances of the adaptive methods
  double activation_tolerance = 0.01;     ///< for `accurate` and the recommendation
  int threads = 2;                        ///< units run on this many threads (one per rank under MPI)
  /// --shard K/N: compute the units i with i % N == K into their own folder (default
  /// results/<scenario name>/stiffness-shard-K-of-N), for mergeStiffnessShards.
  int shard_index = 0, shard_count = 1;
  /// A folder of an unfinished study of the same options (its study.json): its units are kept.
  std::string resume;
  /// Throws InputError naming the option and value: unknown grid, system or method, negative duration,
  /// tolerances outside (0, 0.1), activation tolerance not positive, threads below 1, a shard
  /// outside 0 .. N - 1.
  void validate() const;
};

/// One system, grid cell and integrator.
struct StiffnessCell {
  std::string system;              ///< neuron, network, hierarchy
  double tau = 0, kappa = 0;
  double stimulus = 0;             ///< S (neuron); 0 for the replays
  std::string integrator;          ///< euler, rk4, cvode_bdf@1e-06, cvode_adams@1e-04, ...
  std::string status;              ///< bounded, diverged, failed
  std::string reason;              ///< why diverged/failed ("" when bounded)
  bool accurate = false;
  double error_max = 0, activation_error_max = 0, final_error = 0;  ///< over the completed steps
  int completed_steps = 0, control_steps = 0;
  long steps = 0, rhs_evaluations = 0, jacobian_evaluations = 0;
  double time_ms = 0;
  /// Explicit methods: the linearized largest stable step [s] (neuron: at the visited fixed points;
  /// replays: hierarchyStepLimit); infinity for CVODE.
  double step_limit = 0;
  /// Replays, explicit methods: the eigenvalue-based limit along the reference (min over samples).
  double eigen_step_limit = 0;
  int rank = 0;                    ///< the MPI rank that computed it (0 without MPI)
};

/// Predicted against measured boundary of an explicit method over the tau grid.
struct StabilityBoundary {
  std::string system, integrator;
  double kappa = 0, stimulus = 0;
  double predicted_tau = 0;        ///< fixed points: the smallest stable tau (continuous)
  int predicted_cell = 0;          ///< first grid index predicted stable with all above it
  int eigen_cell = -1;             ///< replays: the same from the eigenvalues along the run (-1: neuron)
  int measured_cell = 0;           ///< first grid index bounded with all above it (grid size: none)
  double measured_tau = 0;         ///< tau of measured_cell (NaN: none)
  double accurate_tau = 0;         ///< replays: smallest grid tau from which every larger one is accurate (NaN: none)
  bool agrees = false;             ///< |predicted_cell - measured_cell| <= 1
  bool eigen_agrees = false;       ///< replays: |eigen_cell - measured_cell| <= 1
};

/// Eigenvalues of the ODE Jacobian along the reference of one replay cell (every step at the
/// scenario's tau and kappa, 50 samples elsewhere).
struct SpectrumStats {
  std::string system;
  double tau = 0, kappa = 0;
  int dimension = 0, samples = 0;
  double ratio_min = 0, ratio_median = 0, ratio_p90 = 0, ratio_max = 0;  ///< max|Re| / min|Re|, stable eigenvalues
  double rate_max = 0;             ///< max |lambda| over the samples [1/s]
  double slowest_rate = 0;         ///< min over samples of min |Re lambda| [1/s]
  double max_positive_real = 0;    ///< largest Re lambda > 0 (a neuron switching) [1/s]
  double euler_step_limit = 0, rk4_step_limit = 0;  ///< min over samples [s]
};

/// The replays' reference is CVODE Adams at rtol 1e-10 (CVODE BDF at the same tolerance where
/// Adams fails); at the scenario's own cell both are run and compared.
struct ReferenceCheck {
  std::string system;
  double state_difference = 0, activation_difference = 0;  ///< max over steps, max-norm
};

struct Recommendation {
  std::string integrator;          ///< label as in cells.csv
  std::string method;              ///< euler, rk4, cvode_bdf, cvode_adams
  double relative_tolerance = 0, absolute_tolerance = 0;  ///< CVODE
  double stability_margin = 0;     ///< explicit: min(step limits) / dt
  std::string reason;
};

struct StiffnessSummary {
  std::string scenario;
  double dt = 0, tau = 0, kappa = 0;  ///< the scenario's
  std::string out;  ///< the folder the outputs are in
  int ranks = 1;    ///< MPI world size
  bool root = true; ///< false on MPI ranks > 0: their cells went to rank 0, which wrote the outputs
  /// Units computed by each rank and its busy (computing) wall time [s]; one process: its units
  /// and their wall time. Empty for a merged study (of several worlds).
  std::vector<int> rank_units;
  std::vector<double> rank_busy_seconds;
  double load_balance = std::numeric_limits<double>::quiet_NaN();  ///< max busy / mean (WorkDistribution)
  bool complete = true;  ///< false for a shard (--shard K/N, N > 1): its units only, no reports
  std::string network_skill;
  int replay_steps = 0;
  std::vector<double> tau_grid_neuron, tau_grid_replay, kappa_grid, stimulus_grid;
  std::vector<StiffnessCell> cells;
  std::vector<StabilityBoundary> boundaries;
  std::vector<SpectrumStats> spectra;       ///< at the scenario's tau and kappa, per replayed system
  std::vector<SpectrumStats> spectrum_grid; ///< every replay cell
  std::vector<ReferenceCheck> reference_checks;
  int reference_fallbacks = 0;     ///< replay cells whose reference had to be BDF
  Recommendation recommendation;
  double run_time_s = 0;
};

/// Runs the study (progress lines on `progress`) and writes the outputs: study.json (the
/// options that make the study) first, each work unit's result in units/<unit>.txt as it is done
/// (the neuron's kappas, then the replay cells; a shard stops there), then the files above.
StiffnessSummary runStiffnessStudy(const StiffnessOptions& options, std::ostream& progress);

/// `rhomp validate merge` of stiffness shards: the units of the folders of one study (the same
/// study.json identity) into `out` as the single-process study writes it. InputError for folders
/// of another study, a unit found twice, or units missing (each named with its shard's folder).
StiffnessSummary mergeStiffnessShards(const std::vector<std::string>& folders, const std::string& out);

std::string summaryJson(const StiffnessSummary& summary);
std::string summaryMarkdown(const StiffnessSummary& summary);

}  // namespace rhomp::validation
