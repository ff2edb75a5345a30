#include "eks/extended_kalman_smoother.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <mutex>
#include <stdexcept>
#include <string>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include "common/input_error.hpp"
#include "common/stopwatch.hpp"
#include "problem/thread_pool.hpp"

namespace rhomp::eks {

namespace {
/// Forward and backward passes per step at most: the first and the re-solves with the variables
/// that leave the domain fixed onto its faces.
constexpr int kBoundPasses = 4;
/// A thread evaluating the costs of a rollout that has caught up with it sleeps until this many
/// more columns are rolled out (one wake-up per batch, not per column).
constexpr int kRolloutWakeBatch = 8;

}  // namespace

void EksSettings::validate() const {
  if (max_sweeps < 0 || !(initial_damping >= 0.0) || !(step_tolerance >= 0.0) || !(relative_decrease_tolerance >= 0.0) ||
      !(progress_tolerance >= 0.0) || !(relinearization_tolerance >= 0.0) || threads < 0)
    throw InputError("eks settings: max_sweeps, initial_damping, the tolerances and threads must not be negative (got max_sweeps " +
                     std::to_string(max_sweeps) + ", initial_damping " + std::to_string(initial_damping) + ", threads " +
                     std::to_string(threads) + ")");
}

/// Everything a solve needs, per time step, sized once per problem. Blocks of the normal
/// equations H delta = -g: diagonal D_t (lower triangle), upper B_t = H(t, t+1).
struct ExtendedKalmanSmoother::Workspace {
  const problem::ChainProblem* problem = nullptr;
  std::uint64_t problem_id = 0;
  int T = 0, n = 0, carried = 0;
  /// Which second-order information beyond Gauss-Newton a linearization adds (EksSettings).
  struct Curvature {
    bool cost = false, transition = false;
  };
  std::vector<std::unique_ptr<problem::ChainData>> data;  ///< per thread
  std::vector<Eigen::VectorXd> weight, root_weight;       ///< W_t = L_t^2 and L_t
  std::vector<Eigen::VectorXd> lower, upper;              ///< the domain
  // The linearization at `states`.
  Eigen::MatrixXd states;
  std::vector<Eigen::MatrixXd> D, B, F;  ///< F_t: df/dx without the carried rows
  std::vector<Eigen::VectorXd> g, e;     ///< gradient, transition error x_{t+1} - f(x_t)
  std::vector<double> step_objective;    ///< l_t + the transition term of t
  std::vector<Eigen::VectorXd> scaling;  ///< diag(D_t), floored: Marquardt's damping scale
  /// Per variable of a step: free, held (delta = 0) or fixed (delta = target, onto a face).
  enum Constraint : char { kFree = 0, kHeld = 1, kFixed = 2 };
  std::vector<Eigen::Array<char, Eigen::Dynamic, 1>> constraint;
  std::vector<Eigen::VectorXd> target;   ///< delta of the fixed variables, 0 elsewhere
  std::vector<char> has_fixed;           ///< per t: any fixed variable
  // Reused transition Jacobians (relinearization tolerance).
  std::vector<Eigen::MatrixXd> cached_F;
  std::vector<Eigen::VectorXd> cached_at;
  std::vector<char> cached;
  // The twisted factorization over the free variables of each step (the held and fixed ones are
  // known: compacting them out makes a step's algebra (free / n)^3 of the full one): forward from
  // t = 0 (S_t = L_t L_t^T, z_t) for t < m, backward from t = T - 1 (the same storage: R_t, w_t)
  // for t > m, the two meeting at m. L_t is the lower triangle of the leading free_count[t]
  // square of factor[t]; free_index[t] lists the free variables, q before the carried ones.
  std::vector<Eigen::MatrixXd> factor;
  std::vector<Eigen::VectorXd> z;
  std::vector<Eigen::VectorXi> free_index;
  std::vector<int> free_count, free_q_count;
  int m = 0;
  /// Scratch of one side of the factorization (they run at the same time): 0 forward, 1 backward.
  struct SideScratch {
    Eigen::MatrixXd M, X;
    Eigen::VectorXd r, y;
  };
  SideScratch side[2];
  std::vector<Eigen::MatrixXd> FtW_thread;  ///< per thread: F^T W_q
  std::vector<Eigen::VectorXd> weighted_error;  ///< per thread: -W_q e_q
  std::vector<Eigen::MatrixXd> curvature_thread;  ///< per thread: the transition's curvature
  /// Per thread, for the curvature's block: storage of at most kCurvatureBlock rows inline, so
  /// that the decomposition allocates nothing (a larger block uses heap-sized matrices).
  using CurvatureBlock = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, 48, 48>;
  std::vector<Eigen::SelfAdjointEigenSolver<CurvatureBlock>> eigen_thread;
  std::vector<Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>> large_eigen_thread;
  Eigen::VectorXd rhs, product;
  Eigen::MatrixXd delta, candidate;
  std::vector<double> candidate_objective;
  std::vector<double> candidate_transition;  ///< per t: the transition term of a rolled-out candidate
  // The pipeline of one linearization: the forward side takes the steps 0, 1, ... as they are
  // linearized, the backward side T - 1, T - 2, ... (each one thread at a time: its token).
  std::unique_ptr<std::atomic<bool>[]> ready;
  std::atomic<bool> forward_token{false}, backward_token{false};
  std::atomic<int> next_forward{0}, next_backward{0};
  double damping = 0.0;
  bool factorization_ok = true;
  std::atomic<int> linearized_transitions{0};

  void prepare(const problem::ChainProblem& p, int threads);
  /// The transition precisions of this solve (a problem may change them with its data).
  void readWeights();
  void linearizeStep(int worker, int t, double tolerance, const Curvature& curvature);
  /// Adds the positive part of the symmetric C (lower triangle; its eigenvalues clipped at 0) to D_t.
  void addPositivePart(int worker, int t, const Eigen::MatrixXd& C);
  void completeStep(int t);
  /// Lists step t's free variables; side.M (lower, leading free_count[t] square) = D_t + mu diag
  /// and side.r = -g_t over them, the known delta of the fixed variables moved to the right-hand
  /// side.
  void reducedStep(int t, SideScratch& side);
  /// Forward: S_t = M - X^T X, X = L_{t-1}^-1 B_{t-1}; z_t = r - X^T L_{t-1}^-1 z_{t-1}.
  void subtractForward(int t, SideScratch& side) const;
  /// Backward: R_t = M - Y^T Y, Y = L_{t+1}^-1 B_t^T; w_t = r - Y^T L_{t+1}^-1 w_{t+1}.
  void subtractBackward(int t, SideScratch& side) const;
  /// L_t from side.M, z_t = side.r (a failed factorization marks factorization_ok false).
  void storeFactor(int t, const SideScratch& side);
  /// x = S_t^-1 x over the free variables of t (x: free_count[t] entries).
  void solveFactor(int t, Eigen::Ref<Eigen::VectorXd> x) const;
  void factorizeForward(int t);
  void factorizeBackward(int t);
  /// The meeting step m: both sides' Schur complements, then delta_m.
  void solveMiddle();
  void advanceForward();
  void advanceBackward();
  /// Linearizes every step of `states` in parallel, the forward pass with damping mu behind it.
  void linearizeAndFactorize(problem::ThreadPool& pool, double mu, double tolerance, const Curvature& curvature);
  /// The factorization again (another damping, or more fixed variables), both sides at once.
  void refactorize(problem::ThreadPool& pool, double mu);
  /// Backward pass: delta, with the held and fixed variables at their values; the two sides
  /// outwards from m on two threads.
  void backward(problem::ThreadPool& pool);
  /// Fixes the free variables that delta takes out of the domain onto its faces; returns how many.
  int fixLeavingVariables();
  /// Frees the fixed variables again (a new damping: a new step).
  void releaseFixed();
  /// The decrease of the undamped Gauss-Newton model along delta.
  double predictedDecrease();
  /// J(candidate), the steps evaluated in parallel and summed in order (the same sum for any
  /// number of threads).
  double evaluateCandidate(problem::ThreadPool& pool);
  /// candidate = x + alpha delta, projected onto the domain.
  void stepCandidate(double alpha);
  /// candidate = x + alpha delta rolled out through the transition with the model's residuals:
  /// x'_{t+1} = f_t(x'_t) + r_t, r_t = e_t + alpha (delta_{t+1} - F_t delta_t) in the rows that
  /// are not carried (the carried ones are linear: x + alpha delta), then projected onto the
  /// domain; returns J(candidate). The rollout is serial in t: one thread rolls out while the
  /// others evaluate the costs of the columns already rolled out, then all share the rest.
  double rolloutCandidate(problem::ThreadPool& pool, double alpha);
  /// The rollout itself on data[worker]: the transition terms go to candidate_transition, each
  /// finished column is published to the cost evaluation (rolled_columns).
  void rollOut(int worker, double alpha);
  /// The costs of the candidate's columns (next_cost_column hands them out), each once its
  /// column is rolled out; the transition terms are candidate_transition's.
  void evaluateRolledOutCosts(int worker);
  /// Publishes that columns [0, columns) of the candidate are final.
  void publishRolledOut(int columns);
  // The rollout's progress (guarded by rollout_mutex): the columns rolled out, and the fewest
  // that a sleeping cost evaluation waits for (0: none sleeps).
  std::mutex rollout_mutex;
  std::condition_variable rollout_advanced;
  int rolled_columns = 0, awaited_columns = 0;
  std::atomic<int> rollout_claimed{0}, next_cost_column{0};
};

void ExtendedKalmanSmoother::Workspace::readWeights() {
  for (int t = 0; t + 1 < T; ++t) {
    root_weight[t] = problem->transitionSqrtPrecision(t);
    if (root_weight[t].size() != n) throw InputError("eks: transitionSqrtPrecision(" + std::to_string(t) + ") has the wrong size");
    weight[t] = root_weight[t].cwiseAbs2();
  }
}

void ExtendedKalmanSmoother::Workspace::prepare(const problem::ChainProblem& p, int threads) {
  if (problem == &p && problem_id == p.id() && static_cast<int>(data.size()) == threads && T == p.steps() &&
      n == p.stateDimension())
    return;
  problem = &p;
  problem_id = p.id();
  T = p.steps();
  n = p.stateDimension();
  carried = p.carriedDimension();
  if (T < 1 || n < 1 || carried < 0 || carried > n)
    throw InputError("eks: the problem needs T >= 1 steps and 0 <= carried <= n (got T = " + std::to_string(T) + ", n = " +
                     std::to_string(n) + ", carried = " + std::to_string(carried) + ")");
  const int nq = n - carried;
  data.clear();
  for (int w = 0; w < threads; ++w) data.push_back(p.createData());
  weight.assign(std::max(T - 1, 0), Eigen::VectorXd(n));
  root_weight = weight;
  lower.assign(T, Eigen::VectorXd(n));
  upper.assign(T, Eigen::VectorXd(n));
  for (int t = 0; t < T; ++t) p.stateDomain(t, lower[t], upper[t]);
  states.resize(n, T);
  D.assign(T, Eigen::MatrixXd(n, n));
  B.assign(std::max(T - 1, 0), Eigen::MatrixXd(n, n));
  F.assign(std::max(T - 1, 0), Eigen::MatrixXd(nq, n));
  g.assign(T, Eigen::VectorXd(n));
  e.assign(std::max(T - 1, 0), Eigen::VectorXd(n));
  step_objective.assign(T, 0.0);
  constraint.assign(T, Eigen::Array<char, Eigen::Dynamic, 1>::Constant(n, kFree));
  target.assign(T, Eigen::VectorXd::Zero(n));
  has_fixed.assign(T, 0);
  scaling.assign(T, Eigen::VectorXd(n));
  cached_F.assign(std::max(T - 1, 0), Eigen::MatrixXd(nq, n));
  cached_at.assign(std::max(T - 1, 0), Eigen::VectorXd(n));
  cached.assign(std::max(T - 1, 0), 0);
  factor.assign(T, Eigen::MatrixXd(n, n));
  z.assign(T, Eigen::VectorXd(n));
  free_index.assign(T, Eigen::VectorXi(n));
  free_count.assign(T, 0);
  free_q_count.assign(T, 0);
  for (SideScratch& scratch : side) {
    scratch.M.resize(n, n);
    scratch.X.resize(n, n);
    scratch.r.resize(n);
    scratch.y.resize(n);
  }
  // The backward side's steps cost about 1.5 times the forward side's (no carried structure).
  m = std::clamp(static_cast<int>(std::lround(0.6 * (T - 1))), 0, T - 1);
  FtW_thread.assign(threads, Eigen::MatrixXd(n, nq));
  weighted_error.assign(threads, Eigen::VectorXd(nq));
  curvature_thread.assign(threads, Eigen::MatrixXd(n, n));
  eigen_thread.assign(threads, Eigen::SelfAdjointEigenSolver<CurvatureBlock>());
  large_eigen_thread.assign(threads, Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>());
  rhs.resize(n);
  product.resize(n);
  delta.resize(n, T);
  candidate.resize(n, T);
  candidate_objective.assign(T, 0.0);
  candidate_transition.assign(T, 0.0);
  ready.reset(new std::atomic<bool>[T]);
}

/// The parts of D_t, g_t, B_t that step t's own functions give (the rest is completeStep's).
void ExtendedKalmanSmoother::Workspace::linearizeStep(int worker, int t, double tolerance, const Curvature& curvature) {
  const problem::ChainProblem& p = *problem;
  problem::ChainData& d = *data[worker];
  const auto x = states.col(t);
  p.calcCostDiff(d, t, x);
  D[t].setZero();
  g[t].setZero();
  p.addCostGaussNewton(d, g[t], D[t]);
  if (curvature.cost) {  // the residuals' own curvature (before the transition moves the workspace)
    Eigen::MatrixXd& C = curvature_thread[worker];
    C.setZero();
    p.addCostCurvature(d, t, C);
    addPositivePart(worker, t, C);
  }
  step_objective[t] = p.costValue(d);
  if (t + 1 == T) {
    scaling[t] = D[t].diagonal();
    return;
  }
  const bool reuse = tolerance > 0.0 && cached[t] && (x - cached_at[t]).cwiseAbs().maxCoeff() <= tolerance;
  if (reuse) {
    p.calcTransition(d, t, x);
    F[t] = cached_F[t];
  } else {
    p.calcTransitionDiff(d, t, x);
    F[t] = d.transition_jacobian;
    cached_F[t] = F[t];
    cached_at[t] = x;
    cached[t] = 1;
    linearized_transitions.fetch_add(1, std::memory_order_relaxed);
  }
  e[t] = states.col(t + 1) - d.next;
  const Eigen::VectorXd& w = weight[t];
  step_objective[t] += 0.5 * e[t].dot(w.cwiseProduct(e[t]));
  // With A = [F; 0 I] (the carried rows): A^T W A = F^T W_q F + [0 0; 0 W_c], A^T W e likewise,
  // B_t = H(t, t+1) = -A^T W.
  const int nq = n - carried;
  Eigen::MatrixXd& FtW = FtW_thread[worker];
  const auto root = root_weight[t].head(nq);
  FtW.noalias() = F[t].transpose() * root.asDiagonal();
  D[t].selfadjointView<Eigen::Lower>().rankUpdate(FtW);
  FtW.array().rowwise() *= root.transpose().array();
  D[t].diagonal().tail(carried) += w.tail(carried);
  g[t].noalias() -= FtW * e[t].head(nq);
  g[t].tail(carried) -= w.tail(carried).cwiseProduct(e[t].tail(carried));
  B[t].leftCols(nq) = -FtW;
  B[t].rightCols(carried).setZero();
  B[t].bottomRightCorner(carried, carried).diagonal() = -w.tail(carried);
  scaling[t] = D[t].diagonal();  // Marquardt's scale from the Gauss-Newton part and the cost's curvature (positive)
  // Beyond Gauss-Newton: sum_k (W e)_k d^2 f_k, where the problem has it (not with a reused F:
  // its curvature belongs to the point F was taken at).
  // Its negative part is left out (its eigenvalues clipped at 0): the model stays convex, so the
  // damped system stays positive definite and the model never promises more than Gauss-Newton.
  if (curvature.transition && !reuse) {
    Eigen::VectorXd& v = weighted_error[worker];
    v = -w.head(nq).cwiseProduct(e[t].head(nq));
    Eigen::MatrixXd& C = curvature_thread[worker];
    C.setZero();
    p.addTransitionCurvature(d, t, v, C);
    addPositivePart(worker, t, C);
  }
}

void ExtendedKalmanSmoother::Workspace::addPositivePart(int worker, int t, const Eigen::MatrixXd& C) {
  int first = n, last = -1;  // the block of variables it covers
  for (int i = 0; i < n; ++i)
    if (!C.col(i).isZero(0.0)) first = std::min(first, i), last = i;
  if (last < first) return;
  const int size = last - first + 1;
  auto add = [&](auto& solver) {
    solver.compute(C.block(first, first, size, size));
    if (solver.info() != Eigen::Success) return;
    auto block = D[t].block(first, first, size, size);
    for (int k = 0; k < size; ++k)
      if (solver.eigenvalues()[k] > 0.0)
        block.template selfadjointView<Eigen::Lower>().rankUpdate(solver.eigenvectors().col(k), solver.eigenvalues()[k]);
  };
  if (size <= CurvatureBlock::MaxRowsAtCompileTime)
    add(eigen_thread[worker]);
  else
    add(large_eigen_thread[worker]);
}

/// D_t and g_t get the transition of t - 1 (the model is then complete and stays intact).
/// Variables on a face of the domain whose descent leaves it are held (delta = 0): the
/// projection would undo their step, and the model would promise a decrease the flat outside
/// cannot give (a projected Gauss-Newton step).
void ExtendedKalmanSmoother::Workspace::completeStep(int t) {
  if (t > 0) {
    D[t].diagonal() += weight[t - 1];
    g[t] += weight[t - 1].cwiseProduct(e[t - 1]);
  }
  for (int i = 0; i < n; ++i) {
    const double x = states(i, t);
    const bool held = (x <= lower[t][i] && g[t][i] > 0.0) || (x >= upper[t][i] && g[t][i] < 0.0);
    constraint[t][i] = held ? kHeld : kFree;
  }
  target[t].setZero();
  has_fixed[t] = 0;
  if (t > 0) scaling[t] += weight[t - 1];
  scaling[t] = scaling[t].cwiseMax(1e-12);
}

/// The system without the held and fixed variables is factorized from both ends (a twisted block
/// Cholesky factorization): forward S_t = D_t + mu diag - B_{t-1}^T S_{t-1}^-1 B_{t-1} for t < m,
/// backward R_t = D_t + mu diag - B_t R_{t+1}^-1 B_t^T for t > m, and at m both complements are
/// subtracted; the back substitutions run outwards from m. The two sides run on two threads.
void ExtendedKalmanSmoother::Workspace::reducedStep(int t, SideScratch& sc) {
  int count = 0, q_count = 0;
  for (int i = 0; i < n; ++i)
    if (constraint[t][i] == kFree) {
      free_index[t][count++] = i;
      q_count += i < n - carried;
    }
  free_count[t] = count;
  free_q_count[t] = q_count;
  sc.y = -g[t];  // the full right-hand side, then its free rows
  if (has_fixed[t]) sc.y.noalias() -= D[t].selfadjointView<Eigen::Lower>() * target[t];
  if (t > 0 && has_fixed[t - 1]) sc.y.noalias() -= B[t - 1].transpose() * target[t - 1];
  if (t + 1 < T && has_fixed[t + 1]) sc.y.noalias() -= B[t] * target[t + 1];
  const Eigen::VectorXi& f = free_index[t];
  for (int b = 0; b < count; ++b) {
    for (int a = b; a < count; ++a) sc.M(a, b) = D[t](f[a], f[b]);
    sc.M(b, b) += damping * scaling[t][f[b]];
    sc.r[b] = sc.y[f[b]];
  }
}

void ExtendedKalmanSmoother::Workspace::subtractForward(int t, SideScratch& sc) const {
  // B's carried columns are diagonal in its carried rows ([0; -W_c]), so their part of X is
  // [0; L_cc^-1 (-W_c)]: solved and multiplied as a block of the carried rows (a third less work).
  const Eigen::VectorXi &f = free_index[t], &fp = free_index[t - 1];
  const int count = free_count[t], q_count = free_q_count[t], c_count = count - q_count;
  const int prev = free_count[t - 1], prev_q = free_q_count[t - 1], prev_c = prev - prev_q;
  auto Xq = sc.X.topLeftCorner(prev, q_count);
  auto Xc = sc.X.block(0, q_count, prev_c, c_count);  // the carried columns' rows among the carried ones of t - 1
  const Eigen::MatrixXd& Bp = B[t - 1];
  for (int b = 0; b < q_count; ++b)
    for (int a = 0; a < prev; ++a) Xq(a, b) = Bp(fp[a], f[b]);
  for (int b = 0; b < c_count; ++b)
    for (int a = 0; a < prev_c; ++a) Xc(a, b) = fp[prev_q + a] == f[q_count + b] ? Bp(f[q_count + b], f[q_count + b]) : 0.0;
  const auto L = factor[t - 1].topLeftCorner(prev, prev).triangularView<Eigen::Lower>();
  L.solveInPlace(Xq);
  factor[t - 1].block(prev_q, prev_q, prev_c, prev_c).triangularView<Eigen::Lower>().solveInPlace(Xc);
  sc.M.topLeftCorner(q_count, q_count).selfadjointView<Eigen::Lower>().rankUpdate(Xq.transpose(), -1.0);
  sc.M.block(q_count, 0, c_count, q_count).noalias() -= Xc.transpose() * Xq.bottomRows(prev_c);
  sc.M.block(q_count, q_count, c_count, c_count).selfadjointView<Eigen::Lower>().rankUpdate(Xc.transpose(), -1.0);
  auto y = sc.y.head(prev);
  y = z[t - 1].head(prev);
  L.solveInPlace(y);
  sc.r.head(q_count).noalias() -= Xq.transpose() * y;
  sc.r.segment(q_count, c_count).noalias() -= Xc.transpose() * y.tail(prev_c);
}

void ExtendedKalmanSmoother::Workspace::subtractBackward(int t, SideScratch& sc) const {
  const Eigen::VectorXi &f = free_index[t], &fn = free_index[t + 1];
  const int count = free_count[t], next = free_count[t + 1];
  auto X = sc.X.topLeftCorner(next, count);  // rows: x_{t+1}, columns: x_t
  for (int b = 0; b < count; ++b)
    for (int a = 0; a < next; ++a) X(a, b) = B[t](f[b], fn[a]);
  const auto L = factor[t + 1].topLeftCorner(next, next).triangularView<Eigen::Lower>();
  L.solveInPlace(X);
  sc.M.topLeftCorner(count, count).selfadjointView<Eigen::Lower>().rankUpdate(X.transpose(), -1.0);
  auto y = sc.y.head(next);
  y = z[t + 1].head(next);
  L.solveInPlace(y);
  sc.r.head(count).noalias() -= X.transpose() * y;
}

void ExtendedKalmanSmoother::Workspace::storeFactor(int t, const SideScratch& sc) {
  const int count = free_count[t];
  auto L = factor[t].topLeftCorner(count, count);
  L.triangularView<Eigen::Lower>() = sc.M.topLeftCorner(count, count);
  z[t].head(count) = sc.r.head(count);
  if (count == 0) return;
  const Eigen::LLT<Eigen::Ref<Eigen::MatrixXd>> llt(L);  // in place: L's lower triangle becomes the factor
  if (llt.info() != Eigen::Success) factorization_ok = false;
}

void ExtendedKalmanSmoother::Workspace::solveFactor(int t, Eigen::Ref<Eigen::VectorXd> x) const {
  const int count = free_count[t];
  const auto L = factor[t].topLeftCorner(count, count).triangularView<Eigen::Lower>();
  L.solveInPlace(x);
  L.adjoint().solveInPlace(x);
}

void ExtendedKalmanSmoother::Workspace::factorizeForward(int t) {
  SideScratch& sc = side[0];
  reducedStep(t, sc);
  if (t > 0) subtractForward(t, sc);
  storeFactor(t, sc);
}

void ExtendedKalmanSmoother::Workspace::factorizeBackward(int t) {
  SideScratch& sc = side[1];
  reducedStep(t, sc);
  if (t + 1 < T) subtractBackward(t, sc);
  storeFactor(t, sc);
}

void ExtendedKalmanSmoother::Workspace::solveMiddle() {
  SideScratch& sc = side[0];
  reducedStep(m, sc);
  if (m > 0) subtractForward(m, sc);
  if (m + 1 < T) subtractBackward(m, sc);
  storeFactor(m, sc);
}

/// Each side factorizes the steps that are linearized, in its order, one thread at a time (its
/// token). A backward step t also needs t - 1 linearized (completeStep adds its transition).
void ExtendedKalmanSmoother::Workspace::advanceForward() {
  for (;;) {
    if (forward_token.exchange(true)) return;  // another thread has this side
    int t = next_forward.load();
    while (t < m && ready[t].load()) {
      completeStep(t);
      factorizeForward(t);
      next_forward.store(++t);
    }
    forward_token.store(false);
    // A step may have become ready after the last check and before the token was released.
    if (!(t < m && ready[t].load())) return;
  }
}

void ExtendedKalmanSmoother::Workspace::advanceBackward() {
  auto readyAt = [&](int t) { return t > m && ready[t].load() && ready[t - 1].load(); };
  for (;;) {
    if (backward_token.exchange(true)) return;
    int t = next_backward.load();
    while (readyAt(t)) {
      completeStep(t);
      factorizeBackward(t);
      next_backward.store(--t);
    }
    backward_token.store(false);
    if (!readyAt(t)) return;
  }
}

/// delta over the free variables (the held and fixed are known and left out of S_t):
/// delta_m = S_m^-1 z_m, then outwards: delta_t = S_t^-1 (z_t - B_t delta_{t+1}) below m,
/// delta_t = R_t^-1 (w_t - B_{t-1}^T delta_{t-1}) above, each over the free rows.
void ExtendedKalmanSmoother::Workspace::backward(problem::ThreadPool& pool) {
  // rhs: full-size product with the neighbour's delta; solved over the free rows, scattered.
  auto solve = [&](int t, Eigen::VectorXd& product_full, Eigen::VectorXd& compact) {
    const int count = free_count[t];
    const Eigen::VectorXi& f = free_index[t];
    auto x = compact.head(count);
    for (int a = 0; a < count; ++a) x[a] = z[t][a] - product_full[f[a]];
    solveFactor(t, x);
    delta.col(t).setZero();
    for (int a = 0; a < count; ++a) delta(f[a], t) = x[a];
  };
  rhs.setZero();
  solve(m, rhs, side[0].r);
  pool.run(2, [&](int, int which) {
    SideScratch& sc = side[which];  // the factorization's scratch, free now
    if (which == 0)
      for (int t = m - 1; t >= 0; --t) {
        sc.y.noalias() = B[t] * delta.col(t + 1);
        solve(t, sc.y, sc.r);
      }
    else
      for (int t = m + 1; t < T; ++t) {
        sc.y.noalias() = B[t - 1].transpose() * delta.col(t - 1);
        solve(t, sc.y, sc.r);
      }
  });
  for (int t = 0; t < T; ++t)
    if (has_fixed[t]) delta.col(t) += target[t];
}

int ExtendedKalmanSmoother::Workspace::fixLeavingVariables() {
  int fixed = 0;
  for (int t = 0; t < T; ++t)
    for (int i = 0; i < n; ++i) {
      if (constraint[t][i] != kFree) continue;
      const double x = states(i, t) + delta(i, t);
      if (x >= lower[t][i] && x <= upper[t][i]) continue;
      constraint[t][i] = kFixed;
      target[t][i] = (x < lower[t][i] ? lower[t][i] : upper[t][i]) - states(i, t);
      has_fixed[t] = 1;
      ++fixed;
    }
  return fixed;
}

void ExtendedKalmanSmoother::Workspace::releaseFixed() {
  for (int t = 0; t < T; ++t) {
    if (!has_fixed[t]) continue;
    for (int i = 0; i < n; ++i)
      if (constraint[t][i] == kFixed) constraint[t][i] = kFree;
    target[t].setZero();
    has_fixed[t] = 0;
  }
}

/// -(g^T delta + delta^T H delta / 2), H = tridiag(B^T, D, B).
double ExtendedKalmanSmoother::Workspace::predictedDecrease() {
  double decrease = 0.0;
  for (int t = 0; t < T; ++t) {
    const auto d = delta.col(t);
    product.noalias() = D[t].selfadjointView<Eigen::Lower>() * d;
    decrease -= g[t].dot(d) + 0.5 * d.dot(product);
    if (t + 1 == T) continue;
    product.noalias() = B[t] * delta.col(t + 1);
    decrease -= d.dot(product);
  }
  return decrease;
}

ExtendedKalmanSmoother::ExtendedKalmanSmoother(const EksSettings& settings)
    : settings_(settings), pool_(nullptr), workspace_(std::make_unique<Workspace>()) {
  settings_.validate();
  pool_ = std::make_unique<problem::ThreadPool>(settings_.threads);
}

ExtendedKalmanSmoother::~ExtendedKalmanSmoother() = default;
ExtendedKalmanSmoother::ExtendedKalmanSmoother(ExtendedKalmanSmoother&&) noexcept = default;

int ExtendedKalmanSmoother::threads() const { return pool_->threads(); }

void ExtendedKalmanSmoother::Workspace::linearizeAndFactorize(problem::ThreadPool& pool, double mu, double tolerance,
                                                              const Curvature& curvature) {
  releaseFixed();  // the factorization reads the neighbours' fixed variables before they complete
  damping = mu;
  factorization_ok = true;
  next_forward.store(0);
  next_backward.store(T - 1);
  forward_token.store(false);
  backward_token.store(false);
  for (int t = 0; t < T; ++t) ready[t].store(false);
  // The steps in the order both sides need them: 0, T - 1, 1, T - 2, ...
  pool.run(T, [&](int worker, int i) {
    const int t = i % 2 == 0 ? i / 2 : T - 1 - i / 2;
    linearizeStep(worker, t, tolerance, curvature);
    ready[t].store(true);
    advanceForward();
    advanceBackward();
  });
  if (next_forward.load() != m || next_backward.load() != m)
    throw std::logic_error("eks: the factorization did not reach the meeting step");
  completeStep(m);
  solveMiddle();
}

void ExtendedKalmanSmoother::Workspace::refactorize(problem::ThreadPool& pool, double mu) {
  damping = mu;
  factorization_ok = true;
  pool.run(2, [&](int, int which) {
    if (which == 0)
      for (int t = 0; t < m; ++t) factorizeForward(t);
    else
      for (int t = T - 1; t > m; --t) factorizeBackward(t);
  });
  solveMiddle();
}

void ExtendedKalmanSmoother::Workspace::stepCandidate(double alpha) {
  for (int t = 0; t < T; ++t)
    candidate.col(t) = (states.col(t) + alpha * delta.col(t)).cwiseMax(lower[t]).cwiseMin(upper[t]);
}

double ExtendedKalmanSmoother::Workspace::rolloutCandidate(problem::ThreadPool& pool, double alpha) {
  rolled_columns = awaited_columns = 0;
  rollout_claimed.store(0);
  next_cost_column.store(0);
  // The first thread to arrive rolls out (it never waits); a thread that arrives later evaluates
  // costs behind it and sleeps when it has caught up: nothing spins, and any order of arrival
  // (a solo run's caller playing every slot in turn included) completes.
  pool.run(pool.threads(), [&](int worker, int) {
    if (rollout_claimed.fetch_add(1) == 0) {
      try {
        rollOut(worker, alpha);
      } catch (...) {
        publishRolledOut(T);  // the others stop waiting; the pool rethrows this
        throw;
      }
    }
    evaluateRolledOutCosts(worker);
  });
  double objective = 0.0;
  for (const double value : candidate_objective) objective += value;
  return objective;
}

void ExtendedKalmanSmoother::Workspace::publishRolledOut(int columns) {
  bool wake = false;
  {
    std::lock_guard<std::mutex> lock(rollout_mutex);
    rolled_columns = columns;
    wake = awaited_columns > 0 && columns >= awaited_columns;
    if (wake) awaited_columns = 0;
  }
  if (wake) rollout_advanced.notify_all();
}

void ExtendedKalmanSmoother::Workspace::rollOut(int worker, double alpha) {
  const problem::ChainProblem& p = *problem;
  problem::ChainData& d = *data[worker];
  const int nq = n - carried;
  candidate.col(0) = (states.col(0) + alpha * delta.col(0)).cwiseMax(lower[0]).cwiseMin(upper[0]);
  publishRolledOut(1);
  for (int t = 0; t + 1 < T; ++t) {
    p.calcTransition(d, t, candidate.col(t));
    auto next = candidate.col(t + 1);
    next = states.col(t + 1) + alpha * delta.col(t + 1);
    product.head(nq).noalias() = F[t] * delta.col(t);
    next.head(nq) = d.next.head(nq) + e[t].head(nq) + alpha * (delta.col(t + 1).head(nq) - product.head(nq));
    next = next.cwiseMax(lower[t + 1]).cwiseMin(upper[t + 1]);
    const auto error = next - d.next;
    candidate_transition[t] = 0.5 * error.dot(weight[t].cwiseProduct(error));
    publishRolledOut(t + 2);
  }
}

void ExtendedKalmanSmoother::Workspace::evaluateRolledOutCosts(int worker) {
  const problem::ChainProblem& p = *problem;
  problem::ChainData& d = *data[worker];
  for (int t; (t = next_cost_column.fetch_add(1)) < T;) {
    // Step t's objective needs columns t and t + 1 (its transition term).
    std::unique_lock<std::mutex> lock(rollout_mutex);
    if (rolled_columns < std::min(T, t + 2)) {
      const int needed = std::min(T, t + 1 + kRolloutWakeBatch);
      while (rolled_columns < needed) {
        awaited_columns = awaited_columns > 0 ? std::min(awaited_columns, needed) : needed;
        rollout_advanced.wait(lock);
      }
    }
    lock.unlock();
    p.calcCost(d, t, candidate.col(t));
    candidate_objective[t] = p.costValue(d) + (t + 1 < T ? candidate_transition[t] : 0.0);
  }
}

double ExtendedKalmanSmoother::Workspace::evaluateCandidate(problem::ThreadPool& pool) {
  const problem::ChainProblem& p = *problem;
  pool.run(T, [&](int worker, int t) {
    problem::ChainData& d = *data[worker];
    const auto x = candidate.col(t);
    p.calcCost(d, t, x);
    double value = p.costValue(d);
    if (t + 1 < T) {
      p.calcTransition(d, t, x);
      const auto error = candidate.col(t + 1) - d.next;
      value += 0.5 * error.dot(weight[t].cwiseProduct(error));
    }
    candidate_objective[t] = value;
  });
  double objective = 0.0;
  for (const double value : candidate_objective) objective += value;
  return objective;
}

EksResult ExtendedKalmanSmoother::solve(const problem::ChainProblem& problem, const Eigen::Ref<const Eigen::MatrixXd>& initial,
                                        const std::atomic<bool>* interrupt) {
  Workspace& ws = *workspace_;
  ws.prepare(problem, pool_->threads());
  ws.readWeights();
  if (initial.rows() != ws.n || initial.cols() != ws.T)
    throw InputError("eks: the initial trajectory is " + std::to_string(initial.rows()) + " x " + std::to_string(initial.cols()) +
                     ", the problem needs " + std::to_string(ws.n) + " x " + std::to_string(ws.T));
  EksResult result;
  result.objective_history.reserve(settings_.max_sweeps + 1);
  ws.states = initial;
  std::fill(ws.cached.begin(), ws.cached.end(), 0);
  const Workspace::Curvature curvature{settings_.cost_curvature, settings_.transition_curvature};
  ws.linearized_transitions.store(0);
  double damping = settings_.initial_damping, nu = 2.0;
  bool linearized = false;
  // J(initial): from the first linearization (its step objectives), or evaluated when no sweep runs.
  auto started = std::chrono::steady_clock::now();
  if (settings_.max_sweeps > 0 && !(interrupt && interrupt->load())) {
    ws.linearizeAndFactorize(*pool_, damping, settings_.relinearization_tolerance, curvature);
    linearized = true;
    result.linearizations = 1;
    result.objective = 0.0;
    for (const double value : ws.step_objective) result.objective += value;
    result.times.linearize += millisecondsSince(started);
  } else {
    ws.candidate = ws.states;
    result.objective = ws.evaluateCandidate(*pool_);
    result.times.evaluate += millisecondsSince(started);
  }
  result.initial_objective = result.objective;
  result.objective_history.push_back(result.objective);

  for (int sweep = 0; sweep < settings_.max_sweeps; ++sweep) {
    if (interrupt && interrupt->load()) {
      result.interrupted = true;
      break;
    }
    started = std::chrono::steady_clock::now();
    if (!linearized) {
      ws.linearizeAndFactorize(*pool_, damping, settings_.relinearization_tolerance, curvature);
      linearized = true;
      ++result.linearizations;
      result.times.linearize += millisecondsSince(started);
      started = std::chrono::steady_clock::now();
    } else if (sweep > 0) {
      ws.releaseFixed();
      ws.refactorize(*pool_, damping);
    }
    ++result.sweeps;
    bool rejected = !ws.factorization_ok;
    double predicted = 0.0;
    if (!rejected) {
      // A variable the step takes out of the domain is fixed onto its face and the others solved
      // again (an active-set step on the model): clipping it instead would break the model's
      // balance of the other variables (a clipped activation, q's transition no longer matched).
      ws.backward(*pool_);
      ++result.forward_passes;
      for (int pass = 1; pass < kBoundPasses && ws.factorization_ok && ws.fixLeavingVariables() > 0; ++pass) {
        ++result.forward_passes;
        ws.refactorize(*pool_, damping);
        ws.backward(*pool_);
      }
      rejected = !ws.factorization_ok;
      predicted = ws.predictedDecrease();
    }
    result.times.factorize += millisecondsSince(started);
    if (!rejected && ws.delta.cwiseAbs().maxCoeff() < settings_.step_tolerance) {  // at a stationary point of the model
      result.converged = true;
      break;
    }
    double decrease = -1.0, objective = 0.0;
    bool halved = false;  // the full step raised J, half of it lowers it
    // The candidate in the problem's domain (activations in [0, 1]), rolled out through the
    // transition where the settings say so.
    auto evaluate = [&](double alpha) {
      if (settings_.rollout) return ws.rolloutCandidate(*pool_, alpha);
      ws.stepCandidate(alpha);
      return ws.evaluateCandidate(*pool_);
    };
    if (!rejected) {
      started = std::chrono::steady_clock::now();
      objective = evaluate(1.0);
      decrease = result.objective - objective;
      rejected = !(std::isfinite(objective) && decrease >= 0.0);
      if (rejected) {  // the half step costs one evaluation where a rejection costs a refactorization too
        objective = evaluate(0.5);
        decrease = result.objective - objective;
        halved = std::isfinite(objective) && decrease >= 0.0;
        rejected = !halved;
      }
      result.times.evaluate += millisecondsSince(started);
    }
    if (!rejected) {  // accept
      const double gain_ratio = predicted > 0.0 ? decrease / predicted : 1.0;
      const double step = (halved ? 0.5 : 1.0) * ws.delta.cwiseAbs().maxCoeff();
      ws.states.swap(ws.candidate);
      result.objective = objective;
      result.objective_history.push_back(objective);
      ++result.accepted;
      linearized = false;
      // Nielsen's update; after a half step the model promised too much at the full one: more damping.
      damping = halved ? std::max(damping, 1e-9) * 2.0 : damping * std::max(1.0 / 3.0, 1.0 - std::pow(2.0 * gain_ratio - 1.0, 3));
      nu = 2.0;
      if (step < settings_.step_tolerance ||
          decrease <= settings_.relative_decrease_tolerance * std::max(1.0, std::abs(objective)) ||
          decrease <= settings_.progress_tolerance * (result.initial_objective - objective)) {
        result.converged = true;
        break;
      }
    } else {  // reject: the linearization promised too much (or S was not positive definite)
      damping = std::max(damping, 1e-9) * nu;
      nu *= 2.0;
    }
  }
  result.states = ws.states;
  result.final_damping = damping;
  result.transition_linearizations = ws.linearized_transitions.load();
  return result;
}

Eigen::MatrixXd ExtendedKalmanSmoother::calcStep(const problem::ChainProblem& problem, const Eigen::Ref<const Eigen::MatrixXd>& states,
                                                 double damping, double* predicted_decrease) {
  Workspace& ws = *workspace_;
  ws.prepare(problem, pool_->threads());
  ws.readWeights();
  ws.states = states;
  std::fill(ws.cached.begin(), ws.cached.end(), 0);
  ws.linearizeAndFactorize(*pool_, damping, 0.0, {settings_.cost_curvature, settings_.transition_curvature});
  if (!ws.factorization_ok) throw std::runtime_error("eks: the damped Gauss-Newton matrix is not positive definite");
  ws.backward(*pool_);
  if (predicted_decrease) *predicted_decrease = ws.predictedDecrease();
  return ws.delta;
}

Eigen::MatrixXd ExtendedKalmanSmoother::shifted(const Eigen::Ref<const Eigen::MatrixXd>& states, int steps) {
  const int T = static_cast<int>(states.cols());
  Eigen::MatrixXd result(states.rows(), T);
  for (int t = 0; t < T; ++t) result.col(t) = states.col(std::min(t + steps, T - 1));
  return result;
}

}  // namespace rhomp::eks
