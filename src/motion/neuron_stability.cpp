#include "motion/neuron_stability.hpp"
#include "common/report_format.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>

namespace rhomp::motion {

double neuronDrive(const NeuronParams& p, double u, double s) { return neuronDrive(p, u, sigmoid(u, p.slope), s); }

double neuronDriveDerivative(const NeuronParams& p, double u) { return neuronDriveSlope(p, u, sigmoidDerivative(u, p.slope)); }

std::vector<NeuronFixedPoint> neuronFixedPoints(const NeuronParams& p, double s) {
  std::vector<NeuronFixedPoint> points;
  // For u > U: F(u) <= -u + |h| + |w0| + |s| < 0 (and the mirror for u < -U), kappa >= 0.
  const double bound = std::abs(p.h) + std::abs(p.w0) + std::abs(s) + 1.0;
  constexpr int kCells = 2000;
  const double width = 2.0 * bound / kCells;
  double a = -bound, fa = neuronDrive(p, a, s);
  for (int i = 1; i <= kCells; ++i) {
    const double b = -bound + i * width, fb = neuronDrive(p, b, s);
    if (fa == 0.0 || (fa > 0.0) != (fb > 0.0)) {
      double lo = a, hi = b, flo = fa;
      for (int k = 0; k < 60 && flo != 0.0; ++k) {
        const double mid = 0.5 * (lo + hi), fmid = neuronDrive(p, mid, s);
        if ((fmid > 0.0) == (flo > 0.0)) {
          lo = mid, flo = fmid;
        } else {
          hi = mid;
        }
      }
      const double u = flo == 0.0 ? lo : 0.5 * (lo + hi);
      if (points.empty() || u - points.back().u > 1e-9) points.push_back({u, neuronDriveDerivative(p, u) / p.tau});
    }
    a = b, fa = fb;
  }
  return points;
}

double neuronRestState(const NeuronParams& p) {
  double best = p.h, distance = std::numeric_limits<double>::infinity();
  for (const NeuronFixedPoint& point : neuronFixedPoints(p, 0.0))
    if (point.stable() && std::abs(point.u - p.h) < distance) best = point.u, distance = std::abs(point.u - p.h);
  return best;
}

namespace {

std::complex<double> stabilityFunction(ode::Method method, std::complex<double> z) {
  if (method == ode::Method::ExplicitEuler) return 1.0 + z;
  return 1.0 + z * (1.0 + z * (0.5 + z * (1.0 / 6.0 + z / 24.0)));
}

/// RK4: the negative root of R(z) = 1 other than 0, i.e. of 1 + z/2 + z^2/6 + z^3/24 (bisection).
double rk4Interval() {
  auto g = [](double z) { return 1.0 + z / 2.0 + z * z / 6.0 + z * z * z / 24.0; };
  double lo = -3.0, hi = -2.0;  // g(-3) < 0 < g(-2)
  for (int k = 0; k < 100; ++k) {
    const double mid = 0.5 * (lo + hi);
    (g(mid) < 0.0 ? lo : hi) = mid;
  }
  return -0.5 * (lo + hi);
}

}  // namespace

double realStabilityInterval(ode::Method method) {
  switch (method) {
    case ode::Method::ExplicitEuler:
      return 2.0;
    case ode::Method::Rk4: {
      static const double interval = rk4Interval();
      return interval;
    }
    default:
      return std::numeric_limits<double>::infinity();
  }
}

bool insideStabilityRegion(ode::Method method, std::complex<double> z) {
  if (method != ode::Method::ExplicitEuler && method != ode::Method::Rk4) return true;
  return std::abs(stabilityFunction(method, z)) <= 1.0 + 1e-12;
}

StepLimit neuronStepLimit(const NeuronParams& p, ode::Method method, double s_min, double s_max) {
  StepLimit limit;
  constexpr int kSamples = 33;
  for (int i = 0; i < kSamples; ++i) {
    const double s = s_min + (s_max - s_min) * i / (kSamples - 1.0);
    for (const NeuronFixedPoint& point : neuronFixedPoints(p, s))
      if (point.stable() && -point.eigenvalue > limit.rate)
        limit.rate = -point.eigenvalue, limit.limited_by = "fixed point u = " + format("%.3g", point.u) + " at stimulus " + format("%.3g", s);
  }
  if (limit.rate > 0.0) limit.step = realStabilityInterval(method) / limit.rate;
  return limit;
}

std::pair<double, double> stimulusRange(const MotionModel& model, int e) {
  const Neuron& n = model.neurons()[e];
  double lo = 0.0, hi = 0.0;
  auto input = [&](double coefficient) {  // coefficient * x, x in [0, 1]
    lo += std::min(0.0, coefficient);
    hi += std::max(0.0, coefficient);
  };
  if (n.parent == model.root()) {
    lo += n.excitation, hi += n.excitation;
  } else {
    input(n.excitation);
  }
  for (const auto& [k, w] : n.inhibition) input(-w);
  for (const auto& [node, w] : n.goal_distance) input(-w);
  input(-n.responsibility);
  input(-n.prediction_error);
  input(-n.risk);
  return {lo, hi};
}

StepLimit hierarchyStepLimit(const MotionModel& model, ode::Method method) {
  StepLimit limit;
  std::map<std::pair<double, double>, StepLimit> by_range;  // neurons often share a range
  for (int e = 0; e < model.numNeurons(); ++e) {
    const auto range = stimulusRange(model, e);
    auto found = by_range.find(range);
    if (found == by_range.end()) found = by_range.emplace(range, neuronStepLimit(model.params(), method, range.first, range.second)).first;
    if (found->second.rate > limit.rate) {
      const Neuron& n = model.neurons()[e];
      const std::string child = n.child.kind == NodeRef::Kind::Mp ? model.mps()[n.child.index].name : model.skills()[n.child.index].name;
      limit.rate = found->second.rate;
      limit.limited_by = "neuron " + model.skills()[n.parent].name + "/" + child + " (" + found->second.limited_by + ")";
    }
  }
  for (const MovementPrimitive& mp : model.mps()) {
    const double rate = std::max(mp.gain, mp.tracking_gain);
    if (rate > limit.rate)
      limit.rate = rate, limit.limited_by = "MP " + mp.name + " (" + (mp.gain >= mp.tracking_gain ? "gain " : "tracking gain ") + format("%g", rate) + " 1/s)";
  }
  if (limit.rate > 0.0) limit.step = realStabilityInterval(method) / limit.rate;
  return limit;
}

double explicitStep(const ode::IntegratorSettings& settings, double dt) {
  if (settings.fixed_step <= 0.0) return dt;
  return dt / std::max(1.0, std::ceil(dt / settings.fixed_step - 1e-9));
}

std::string explicitStabilityWarning(const MotionModel& model, const ode::IntegratorSettings& settings, double dt) {
  if (settings.method != ode::Method::ExplicitEuler && settings.method != ode::Method::Rk4) return "";
  const StepLimit limit = hierarchyStepLimit(model, settings.method);
  const double step = explicitStep(settings, dt);
  if (!(step > limit.step)) return "";
  const NeuronParams& p = model.params();
  return std::string("parameters.integrator: ") + ode::toString(settings.method) + " at a step of " + format("%.4g", 1e3 * step) +
         " ms is past its linearized stability limit of " + format("%.4g", 1e3 * limit.step) + " ms (tau " + format("%g", p.tau) +
         ", kappa " + format("%g", p.kappa) + "; set by " + limit.limited_by + ", the worst case of the stimuli its weights allow): " +
         "the MP layer may oscillate or diverge; use cvode_adams with relative_tolerance 1e-6 (the fastest accurate integrator "
         "where the explicit ones break, rhomp validate stiffness), cvode_bdf, or an integrator step below " +
         format("%.4g", 1e3 * limit.step) + " ms";
}

}  // namespace rhomp::motion
