#include "problem/chain_problem.hpp"

#include <algorithm>
#include <atomic>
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
  int widest = 0, tallest = 0;
  for (const CostTerm& term : terms_) {
    data.term_jacobian.emplace_back(Eigen::MatrixXd::Zero(term.dimension, term.shape == TermShape::Dense ? term.variables : 1));
    if (term.shape == TermShape::Dense) widest = std::max(widest, term.variables), tallest = std::max(tallest, term.dimension);
  }
  data.compact_jacobian.resize(tallest, widest);
  data.compact_residual.resize(tallest);
  data.next = Eigen::VectorXd::Zero(n);
  data.transition_jacobian = Eigen::MatrixXd::Zero(n - carriedDimension(), n);
}

double ChainProblem::calcObjective(ChainData& data, const Eigen::Ref<const Eigen::MatrixXd>& states) const {
  // Summed step by step, l_t + the transition term of t, as the solvers sum it (the same bits).
  double objective = 0.0;
  for (int t = 0; t < steps(); ++t) {
    calcCost(data, t, states.col(t));
    double value = 0.5 * data.residual.squaredNorm();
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
    for (std::size_t k = 0; k < terms_.size(); ++k)
      terms[static_cast<Eigen::Index>(k)] += 0.5 * data.residual.segment(terms_[k].offset, terms_[k].dimension).squaredNorm();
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

void ChainProblem::addCostGaussNewton(ChainData& data, Eigen::Ref<Eigen::VectorXd> gradient, Eigen::Ref<Eigen::MatrixXd> hessian) const {
  for (std::size_t k = 0; k < terms_.size(); ++k) {
    const CostTerm& term = terms_[k];
    const Eigen::MatrixXd& J = data.term_jacobian[k];
    const auto r = data.residual.segment(term.offset, term.dimension);
    if (term.shape == TermShape::Diagonal) {
      gradient.segment(term.first, term.variables) += J.col(0).cwiseProduct(r);
      hessian.diagonal().segment(term.first, term.variables) += J.col(0).cwiseAbs2();
      continue;
    }
    // Dense: most collision and joint-limit rows are zero away from contact and limits.
    int rows = 0;
    for (int i = 0; i < term.dimension; ++i)
      if (!J.row(i).isZero(0.0)) {
        data.compact_jacobian.row(rows).head(term.variables) = J.row(i);
        data.compact_residual[rows++] = r[i];
      }
    if (rows == 0) continue;
    const auto compact = data.compact_jacobian.topLeftCorner(rows, term.variables);
    gradient.segment(term.first, term.variables).noalias() += compact.transpose() * data.compact_residual.head(rows);
    hessian.block(term.first, term.first, term.variables, term.variables).selfadjointView<Eigen::Lower>().rankUpdate(compact.transpose());
  }
}

}  // namespace rhomp::problem
