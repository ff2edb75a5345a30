#include "stiffness/stiffness_recommendation.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "stiffness/stiffness_report.hpp"

namespace rhomp::validation {

bool wants(const StiffnessOptions& options, const char* system) {
  return std::find(options.systems.begin(), options.systems.end(), system) != options.systems.end();
}

/// The recommendation: at the scenario's tau and kappa, of the widest replayed system.
void recommend(const StiffnessOptions& options, StiffnessSummary& summary) {
  const std::string basis = wants(options, "hierarchy") ? "hierarchy" : wants(options, "network") ? "network" : "";
  if (!basis.empty()) {
    const StiffnessCell* best = nullptr;
    double best_margin = 0.0;
    std::ostringstream rejected;
    for (const StiffnessCell& c : summary.cells) {
      if (c.system != basis || std::abs(c.tau - summary.tau) > 1e-12 * summary.tau || c.kappa != summary.kappa) continue;
      const double limit = std::min(c.step_limit, c.eigen_step_limit);
      const double margin = limit / summary.dt;
      if (!c.accurate || margin < 2.0) {
        rejected << " " << c.integrator << " (" << (c.accurate ? "stability margin " + shortNumber(margin, 2) : c.status == "bounded" ? "activation error " + shortNumber(c.activation_error_max, 2) : c.status) << ")";
        continue;
      }
      if (!best || c.time_ms < best->time_ms) best = &c, best_margin = margin;
    }
    Recommendation& r = summary.recommendation;
    if (best) {
      r.integrator = best->integrator;
      r.method = best->integrator.substr(0, best->integrator.find('@'));
      if (best->integrator.find('@') != std::string::npos) {
        r.relative_tolerance = std::stod(best->integrator.substr(best->integrator.find('@') + 1));
        r.absolute_tolerance = r.relative_tolerance * 1e-2;
      }
      r.stability_margin = std::isfinite(best_margin) ? best_margin : std::numeric_limits<double>::infinity();
      std::ostringstream reason;
      reason << "the fastest integrator of the " << basis << " at tau " << shortNumber(summary.tau) << " s, kappa " << shortNumber(summary.kappa)
             << " that stays bounded with an activation error within " << shortNumber(options.activation_tolerance) << " ("
             << shortNumber(best->activation_error_max, 2) << ") and, if explicit, a linearized stability margin of at least 2 ("
             << (std::isfinite(best_margin) ? shortNumber(best_margin, 3) : std::string("unconditional")) << "): " << shortNumber(best->time_ms, 3)
             << " ms for " << best->control_steps << " control steps";
      for (const StiffnessCell& c : summary.cells)
        if (c.system == basis && c.tau == best->tau && c.kappa == best->kappa && &c != best && c.status == "bounded")
          reason << "; " << c.integrator << " " << shortNumber(c.time_ms, 3) << " ms";
      if (!rejected.str().empty()) reason << "; not eligible:" << rejected.str();
      r.reason = reason.str();
    } else {
      r.reason = "no integrator met the criteria at the scenario's tau and kappa:" + rejected.str();
    }
  }

}

}  // namespace rhomp::validation
