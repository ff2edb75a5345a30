#include "stiffness/stiffness_report.hpp"

#include <cmath>
#include <fstream>
#include <iomanip>
#include <limits>
#include <map>
#include <sstream>

#include <nlohmann/json.hpp>

#include "common/input_error.hpp"
#include "common/report_format.hpp"

namespace rhomp::validation {

std::string shortNumber(double value, int digits) { return std::isnan(value) ? "-" : number(value, digits); }

double cellTau(const std::vector<double>& grid, int cell) {
  return cell >= 0 && cell < static_cast<int>(grid.size()) ? grid[cell] : std::numeric_limits<double>::quiet_NaN();
}

void writeCells(const std::string& path, const std::vector<StiffnessCell>& cells) {
  std::ofstream out(path);
  if (!out) throw InputError("cannot write '" + path + "'");
  out << std::setprecision(8);
  out << "system,tau_s,kappa,stimulus,integrator,status,accurate,error_max,activation_error_max,final_error,completed_steps,"
         "control_steps,steps,rhs_evaluations,jacobian_evaluations,time_ms,step_limit_s,eigen_step_limit_s,reason,rank\n";
  for (const StiffnessCell& c : cells) {
    std::string reason = "\"";
    for (const char ch : c.reason) reason += ch == '"' ? std::string("\"\"") : std::string(1, ch);
    reason += "\"";
    out << c.system << ',' << c.tau << ',' << c.kappa << ',' << c.stimulus << ',' << c.integrator << ',' << c.status << ','
        << (c.accurate ? 1 : 0) << ',' << c.error_max << ',' << c.activation_error_max << ',' << c.final_error << ',' << c.completed_steps
        << ',' << c.control_steps << ',' << c.steps << ',' << c.rhs_evaluations << ',' << c.jacobian_evaluations << ',' << c.time_ms << ','
        << c.step_limit << ',' << c.eigen_step_limit << ',' << reason << ',' << c.rank << '\n';
  }
}

void writeBoundaries(const std::string& path, const StiffnessSummary& summary) {
  std::ofstream out(path);
  if (!out) throw InputError("cannot write '" + path + "'");
  out << std::setprecision(8);
  out << "system,integrator,kappa,stimulus,predicted_tau_s,predicted_cell_tau_s,eigen_cell_tau_s,measured_tau_s,predicted_cell,eigen_cell,"
         "measured_cell,accurate_tau_s,agrees,eigen_agrees\n";
  for (const StabilityBoundary& b : summary.boundaries) {
    const std::vector<double>& grid = b.system == "neuron" ? summary.tau_grid_neuron : summary.tau_grid_replay;
    out << b.system << ',' << b.integrator << ',' << b.kappa << ',' << b.stimulus << ',' << b.predicted_tau << ','
        << cellTau(grid, b.predicted_cell) << ',' << cellTau(grid, b.eigen_cell) << ',' << b.measured_tau << ',' << b.predicted_cell << ','
        << b.eigen_cell << ',' << b.measured_cell << ',' << b.accurate_tau << ',' << (b.agrees ? 1 : 0) << ','
        << (b.system == "neuron" ? std::string("") : std::to_string(b.eigen_agrees ? 1 : 0)) << '\n';
  }
}


namespace {

std::string milliseconds(double seconds) { return shortNumber(1e3 * seconds) + " ms"; }

nlohmann::json number(double value) {
  if (std::isnan(value)) return nullptr;
  if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
  return value;
}

}  // namespace

std::string summaryJson(const StiffnessSummary& s) {
  nlohmann::json j;
  j["scenario"] = s.scenario;
  j["dt_s"] = s.dt;
  j["tau_s"] = s.tau;
  j["kappa"] = s.kappa;
  j["network_skill"] = s.network_skill;
  j["ranks"] = s.ranks;
  j["rank_units"] = s.rank_units;
  j["rank_busy_seconds"] = s.rank_busy_seconds;
  j["load_balance"] = std::isfinite(s.load_balance) ? nlohmann::json(s.load_balance) : nlohmann::json(nullptr);
  j["replay_steps"] = s.replay_steps;
  j["tau_grid_neuron_s"] = s.tau_grid_neuron;
  j["tau_grid_replay_s"] = s.tau_grid_replay;
  j["kappa_grid"] = s.kappa_grid;
  j["stimulus_grid"] = s.stimulus_grid;
  j["cells"] = s.cells.size();
  std::map<std::string, int> status;
  for (const StiffnessCell& c : s.cells) ++status[c.system + "/" + c.status];
  j["status_counts"] = status;
  int agree = 0, neuron = 0, neuron_agree = 0, eigen_agree = 0;
  j["boundaries"] = nlohmann::json::array();
  for (const StabilityBoundary& b : s.boundaries) {
    agree += b.agrees;
    eigen_agree += b.system != "neuron" && b.eigen_agrees;
    if (b.system == "neuron") ++neuron, neuron_agree += b.agrees;
    const std::vector<double>& grid = b.system == "neuron" ? s.tau_grid_neuron : s.tau_grid_replay;
    j["boundaries"].push_back({{"system", b.system}, {"integrator", b.integrator}, {"kappa", b.kappa}, {"stimulus", b.stimulus},
                               {"predicted_tau_s", number(b.predicted_tau)}, {"predicted_cell_tau_s", number(cellTau(grid, b.predicted_cell))},
                               {"eigen_cell_tau_s", number(cellTau(grid, b.eigen_cell))}, {"measured_tau_s", number(b.measured_tau)},
                               {"accurate_tau_s", number(b.accurate_tau)}, {"agrees_within_one_cell", b.agrees},
                               {"eigen_agrees_within_one_cell", b.system == "neuron" ? nlohmann::json(nullptr) : nlohmann::json(b.eigen_agrees)}});
  }
  j["boundaries_agreeing"] = agree;
  j["replay_boundaries_agreeing_with_eigenvalues"] = eigen_agree;
  j["neuron_boundaries"] = neuron;
  j["neuron_boundaries_agreeing"] = neuron_agree;
  j["spectra"] = nlohmann::json::array();
  for (const SpectrumStats& x : s.spectra)
    j["spectra"].push_back({{"system", x.system}, {"dimension", x.dimension}, {"samples", x.samples}, {"stiffness_ratio_min", number(x.ratio_min)},
                            {"stiffness_ratio_median", number(x.ratio_median)}, {"stiffness_ratio_p90", number(x.ratio_p90)},
                            {"stiffness_ratio_max", number(x.ratio_max)}, {"max_abs_eigenvalue", number(x.rate_max)},
                            {"slowest_rate", number(x.slowest_rate)}, {"max_positive_real", number(x.max_positive_real)},
                            {"euler_step_limit_s", number(x.euler_step_limit)}, {"rk4_step_limit_s", number(x.rk4_step_limit)}});
  j["reference_checks"] = nlohmann::json::array();
  for (const ReferenceCheck& c : s.reference_checks)
    j["reference_checks"].push_back({{"system", c.system}, {"state_difference", number(c.state_difference)},
                                     {"activation_difference", number(c.activation_difference)}});
  j["reference_fallbacks"] = s.reference_fallbacks;
  j["own_cell"] = nlohmann::json::array();
  for (const StiffnessCell& c : s.cells)
    if (c.system != "neuron" && std::abs(c.tau - s.tau) <= 1e-12 * s.tau && c.kappa == s.kappa)
      j["own_cell"].push_back({{"system", c.system}, {"integrator", c.integrator}, {"status", c.status}, {"error_max", number(c.error_max)},
                               {"activation_error_max", number(c.activation_error_max)}, {"steps", c.steps}, {"rhs_evaluations", c.rhs_evaluations},
                               {"jacobian_evaluations", c.jacobian_evaluations}, {"time_ms", c.time_ms}, {"step_limit_s", number(c.step_limit)},
                               {"eigen_step_limit_s", number(c.eigen_step_limit)}});
  const Recommendation& r = s.recommendation;
  j["recommendation"] = {{"integrator", r.integrator}, {"method", r.method}, {"relative_tolerance", r.relative_tolerance},
                         {"absolute_tolerance", r.absolute_tolerance}, {"stability_margin", number(r.stability_margin)}, {"reason", r.reason}};
  j["run_time_s"] = s.run_time_s;
  return j.dump(2);
}

std::string summaryMarkdown(const StiffnessSummary& s) {
  std::ostringstream md;
  md << "# ODE stiffness study: " << s.scenario << "\n\n";
  md << "dt = " << milliseconds(s.dt) << ", scenario tau = " << shortNumber(s.tau) << " s, kappa = " << shortNumber(s.kappa);
  if (!s.network_skill.empty()) md << ", network = skill `" << s.network_skill << "`";
  if (s.replay_steps > 0) md << ", " << s.replay_steps << " replayed control steps";
  md << ". Reference at rtol 1e-10, atol 1e-12: CVODE BDF (neuron), CVODE Adams (replays). Explicit methods take one step per dt. "
        "Run time " << shortNumber(s.run_time_s, 3) << " s.\n\n";

  // The scenario's own cell.
  bool any = false;
  for (const StiffnessCell& c : s.cells) any |= c.system != "neuron";
  if (any) {
    md << "## At the scenario's tau and kappa\n\n";
    md << "| system | integrator | status | max error (state) | max activation error | steps | RHS evals | Jacobians | time [ms] | "
          "linearized step limit (fixed points / eigenvalues) |\n|---|---|---|---|---|---|---|---|---|---|\n";
    for (const StiffnessCell& c : s.cells)
      if (c.system != "neuron" && std::abs(c.tau - s.tau) <= 1e-12 * s.tau && c.kappa == s.kappa)
        md << "| " << c.system << " | " << c.integrator << " | " << c.status << " | " << shortNumber(c.error_max, 2) << " | "
           << shortNumber(c.activation_error_max, 2) << " | " << c.steps << " | " << c.rhs_evaluations << " | " << c.jacobian_evaluations << " | "
           << shortNumber(c.time_ms, 3) << " | "
           << (std::isfinite(c.step_limit) ? milliseconds(c.step_limit) + " / " + milliseconds(c.eigen_step_limit) : std::string("-")) << " |\n";
    md << "\n";
  }

  // Maps of the replays over tau at the scenario's kappa: activation error or status per integrator.
  for (const char* system : {"network", "hierarchy"}) {
    std::vector<std::string> labels;
    for (const StiffnessCell& c : s.cells)
      if (c.system == system && std::find(labels.begin(), labels.end(), c.integrator) == labels.end()) labels.push_back(c.integrator);
    if (labels.empty()) continue;
    md << "## " << system << ": max activation error (time [ms]) over tau, kappa = " << shortNumber(s.kappa) << "\n\n| tau [s] |";
    for (const std::string& l : labels) md << " " << l << " |";
    md << " fastest accurate |\n|---|";
    for (std::size_t i = 0; i <= labels.size(); ++i) md << "---|";
    md << "\n";
    for (const double tau : s.tau_grid_replay) {
      md << "| " << shortNumber(tau) << " |";
      const StiffnessCell* fastest = nullptr;
      for (const std::string& l : labels)
        for (const StiffnessCell& c : s.cells)
          if (c.system == system && c.tau == tau && c.kappa == s.kappa && c.integrator == l) {
            md << " " << (c.status == "bounded" ? shortNumber(c.activation_error_max, 2) + " (" + shortNumber(c.time_ms, 2) + ")" : c.status)
               << " |";
            if (c.accurate && (!fastest || c.time_ms < fastest->time_ms)) fastest = &c;
          }
      md << " " << (fastest ? fastest->integrator : std::string("none")) << " |\n";
    }
    md << "\n";
  }

  // Boundaries.
  if (!s.boundaries.empty()) {
    md << "## Explicit stability at dt: predicted against measured boundary (smallest stable tau [s])\n\n";
    md << "Predicted: linearized at the fixed points (neuron: those the reference settles at; replays: over the stimulus ranges and "
          "the MP gains); eigenvalues: the ODE Jacobian along the reference run. Measured: the smallest grid tau from which every larger "
          "tau stays bounded. Agreement within one grid cell. Accurate from: the smallest grid tau from which every larger tau has an "
          "activation error within the tolerance.\n\n";
    md << "| system | integrator | kappa | S | predicted tau | predicted cell | eigenvalue cell | measured | within one cell (predicted / "
          "eigenvalues) | accurate from |\n|---|---|---|---|---|---|---|---|---|---|\n";
    for (const StabilityBoundary& b : s.boundaries) {
      const std::vector<double>& grid = b.system == "neuron" ? s.tau_grid_neuron : s.tau_grid_replay;
      md << "| " << b.system << " | " << b.integrator << " | " << shortNumber(b.kappa) << " | "
         << (b.system == "neuron" ? shortNumber(b.stimulus) : std::string("-")) << " | " << shortNumber(b.predicted_tau) << " | "
         << shortNumber(cellTau(grid, b.predicted_cell)) << " | " << (b.eigen_cell >= 0 ? shortNumber(cellTau(grid, b.eigen_cell)) : std::string("-"))
         << " | " << (std::isnan(b.measured_tau) ? std::string("none") : shortNumber(b.measured_tau)) << " | " << (b.agrees ? "yes" : "no")
         << (b.system == "neuron" ? "" : b.eigen_agrees ? " / yes" : " / no") << " | " << (std::isnan(b.accurate_tau) ? std::string("none") : shortNumber(b.accurate_tau)) << " |\n";
    }
    md << "\n";
  }

  if (!s.spectra.empty()) {
    md << "## Stiffness along the replayed run (tau = " << shortNumber(s.tau) << " s, kappa = " << shortNumber(s.kappa) << ")\n\n";
    md << "| system | dimension | samples | stiffness ratio min / median / p90 / max | max abs(lambda) [1/s] | slowest rate [1/s] | "
          "largest Re lambda > 0 [1/s] | Euler step limit | RK4 step limit |\n|---|---|---|---|---|---|---|---|---|\n";
    for (const SpectrumStats& x : s.spectra)
      md << "| " << x.system << " | " << x.dimension << " | " << x.samples << " | " << shortNumber(x.ratio_min) << " / " << shortNumber(x.ratio_median)
         << " / " << shortNumber(x.ratio_p90) << " / " << shortNumber(x.ratio_max) << " | " << shortNumber(x.rate_max) << " | "
         << shortNumber(x.slowest_rate) << " | " << shortNumber(x.max_positive_real) << " | " << milliseconds(x.euler_step_limit) << " | "
         << milliseconds(x.rk4_step_limit) << " |\n";
    md << "\n";
  }

  if (!s.spectrum_grid.empty()) {
    md << "Over tau at kappa = " << shortNumber(s.kappa) << " (50 samples a cell; spectrum_grid.csv has every kappa):\n\n"
          "| system | tau [s] | stiffness ratio median / p90 / max | max abs(lambda) [1/s] | Euler step limit | RK4 step limit |\n"
          "|---|---|---|---|---|---|\n";
    for (const SpectrumStats& x : s.spectrum_grid)
      if (x.kappa == s.kappa)
        md << "| " << x.system << " | " << shortNumber(x.tau) << " | " << shortNumber(x.ratio_median) << " / " << shortNumber(x.ratio_p90) << " / "
           << shortNumber(x.ratio_max) << " | " << shortNumber(x.rate_max) << " | " << milliseconds(x.euler_step_limit) << " | "
           << milliseconds(x.rk4_step_limit) << " |\n";
    md << "\n";
  }

  if (!s.reference_checks.empty()) {
    md << "Reference check at the scenario's cell (CVODE Adams against CVODE BDF, both at rtol 1e-10): ";
    for (const ReferenceCheck& c : s.reference_checks)
      md << c.system << " state " << shortNumber(c.state_difference, 2) << ", activations " << shortNumber(c.activation_difference, 2) << "; ";
    md << s.reference_fallbacks << " replay cells fell back to the BDF reference.\n\n";
  }

  if (!s.recommendation.reason.empty()) {
    md << "## Recommendation\n\n";
    if (!s.recommendation.integrator.empty()) md << "**" << s.recommendation.integrator << "**: ";
    md << s.recommendation.reason << ".\n";
  }
  return md.str();
}

}  // namespace rhomp::validation
