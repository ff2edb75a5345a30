#include "problem/chain_problem.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace rhomp::problem {

ChainProblem::ChainProblem() {
  static std::atomic<std::uint64_t> next_id{1};
  id_ = next_id.fetch_add(1);
}

void ChainProblem::stateBounds(int, Eigen::Ref<Eigen::VectorXd> lower, Eigen::Ref<Eigen::VectorXd> upper) const {
  lower.setConstant(-std::numeric_limits<double>::infinity());
  upper.setConstant(std::numeric_limits<double>::infinity());
}

void ChainProblem::stateDomain(int t, Eigen::Ref<Eigen::VectorXd> lower, Eigen::Ref<Eigen::VectorXd> upper) const {
  ChainProblem::stateBounds(t, lower, upper);  // unbounded
}

void ChainProblem::setCostTerms(std::vector<CostTerm> terms) {
  residual_dimension_ = 0;
  for (CostTerm& term : terms) {
    if (term.shape == TermShape::Diagonal && term.dimension != term.variables)
      throw std::logic_error("cost term '" + term.name + "': a diagonal term needs as many rows as variables");
    term.offset = residual_dimension_;
    residual_dimension_ += term.dimension;
  }
  terms_ = std::move(terms);
}

void ChainProblem::initData(ChainData& data) const {
  const int n = stateDimension();
  data.residual = Eigen::VectorXd::Zero(residual_dimension_);
  data.term_jacobian.clear();
  data.activation.clear();
  data.activation_gradient.clear();
  data.activation_hessian.clear();
  int widest = 0, tallest = 0;
  for (const CostTerm& term : terms_) {
    data.term_jacobian.emplace_back(Eigen::MatrixXd::Zero(term.dimension, term.shape == TermShape::Dense ? term.variables : 1));
    const int elementwise = term.activation == TermActivation::Elementwise ? term.dimension : 0;
    data.activation.emplace_back(Eigen::VectorXd::Zero(elementwise));
    data.activation_gradient.emplace_back(Eigen::VectorXd::Zero(elementwise));
    data.activation_hessian.emplace_back(Eigen::VectorXd::Zero(elementwise));
    if (term.shape == TermShape::Dense) widest = std::max(widest, term.variables), tallest = std::max(tallest, term.dimension);
  }
  data.compact_jacobian.resize(tallest, widest);
  data.next = Eigen::VectorXd::Zero(n);
  data.transition_jacobian = Eigen::MatrixXd::Zero(n - carriedDimension(), n);
}

double ChainProblem::calcObjective(ChainData& data, const Eigen::Ref<const Eigen::MatrixXd>& states) const {
  // Summed step by step, l_t + the transition term of t, as the solvers sum it (the same bits).
  double objective = 0.0;
  for (int t = 0; t < steps(); ++t) {
    calcCost(data, t, states.col(t));
    double value = costValue(data);
    if (t + 1 < steps()) {
      calcTransition(data, t, states.col(t));
      const auto error = states.col(t + 1) - data.next;
      value += 0.5 * error.dot(transitionSqrtPrecision(t).cwiseAbs2().cwiseProduct(error));
    }
    objective += value;
  }
  return objective;
}

Eigen::VectorXd ChainProblem::calcObjectiveTerms(ChainData& data, const Eigen::Ref<const Eigen::MatrixXd>& states) const {
  Eigen::VectorXd terms = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(terms_.size()) + 1);
  for (int t = 0; t < steps(); ++t) {
    calcCost(data, t, states.col(t));
    for (std::size_t k = 0; k < terms_.size(); ++k) terms[static_cast<Eigen::Index>(k)] += termCost(data, k);
    if (t + 1 == steps()) break;
    calcTransition(data, t, states.col(t));
    terms[terms.size() - 1] += 0.5 * transitionSqrtPrecision(t).cwiseProduct(states.col(t + 1) - data.next).squaredNorm();
  }
  return terms;
}

std::vector<std::string> ChainProblem::objectiveTermNames() const {
  std::vector<std::string> names;
  for (const CostTerm& term : terms_) names.push_back(term.name);
  names.emplace_back("transition");
  return names;
}

void ChainProblem::fullTransitionJacobian(const ChainData& data, Eigen::Ref<Eigen::MatrixXd> jacobian) const {
  const int n = stateDimension(), c = carriedDimension();
  jacobian.topRows(n - c) = data.transition_jacobian;
  jacobian.bottomRows(c).setZero();
  jacobian.bottomRightCorner(c, c).setIdentity();
}

double ChainProblem::termCost(const ChainData& data, std::size_t k) const {
  const CostTerm& term = terms_[k];
  if (term.activation == TermActivation::Elementwise) return data.activation[k].sum();
  return 0.5 * data.residual.segment(term.offset, term.dimension).squaredNorm();
}

double ChainProblem::costValue(const ChainData& data) const {
  double cost = 0.0;
  for (std::size_t k = 0; k < terms_.size(); ++k) cost += termCost(data, k);
  return cost;
}

void ChainProblem::addCostGaussNewton(ChainData& data, Eigen::Ref<Eigen::VectorXd> gradient, Eigen::Ref<Eigen::MatrixXd> hessian) const {
  for (std::size_t k = 0; k < terms_.size(); ++k) {
    const CostTerm& term = terms_[k];
    const Eigen::MatrixXd& J = data.term_jacobian[k];
    const bool elementwise = term.activation == TermActivation::Elementwise;
    // Per row: the gradient weight (r_i, or a_i') and the curvature (1, or a_i'').
    const auto r = data.residual.segment(term.offset, term.dimension);
    auto first = [&](int i) { return elementwise ? data.activation_gradient[k][i] : r[i]; };
    if (term.shape == TermShape::Diagonal) {
      auto g = gradient.segment(term.first, term.variables);
      auto h = hessian.diagonal().segment(term.first, term.variables);
      for (int i = 0; i < term.dimension; ++i) {
        g[i] += J(i, 0) * first(i);
        h[i] += J(i, 0) * J(i, 0) * (elementwise ? data.activation_hessian[k][i] : 1.0);
      }
      continue;
    }
    // Dense: most collision rows are zero away from contact. Rows scaled by sqrt(a'') for the
    // Hessian (a'' >= 0: convex activations); rows without gradient or curvature are skipped.
    int rows = 0;
    for (int i = 0; i < term.dimension; ++i) {
      if (J.row(i).isZero(0.0)) continue;
      const double curvature = elementwise ? data.activation_hessian[k][i] : 1.0;
      if (elementwise && first(i) == 0.0 && curvature == 0.0) continue;
      gradient.segment(term.first, term.variables).noalias() += first(i) * J.row(i).transpose();
      if (curvature <= 0.0) continue;
      data.compact_jacobian.row(rows).head(term.variables) = std::sqrt(curvature) * J.row(i);
      ++rows;
    }
    if (rows == 0) continue;
    const auto compact = data.compact_jacobian.topLeftCorner(rows, term.variables);
    hessian.block(term.first, term.first, term.variables, term.variables).selfadjointView<Eigen::Lower>().rankUpdate(compact.transpose());
  }
}

}  // namespace rhomp::problem
