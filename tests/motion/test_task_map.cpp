#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdlib>
#include <iostream>
#include <random>
#include <string>

#include <gtest/gtest.h>

#include "common/pose.hpp"
#include "motion/task_map.hpp"
#include "test_support.hpp"

using namespace rhomp::motion;
using rhomp::robot::RobotModel;

// Eigen's malloc guard asserts only without NDEBUG; in release builds this counter (as in
// test_no_allocation) sees every malloc of the process while `counting` is set.
#include "malloc_counter.hpp"
using rhomp::test::allocations;
using rhomp::test::counting;

namespace {

struct TaskFixture {
  RobotModel robot = RobotModel::fromUrdfFile(rhomp::test::humanoidUrdf());
  std::vector<Eigen::Isometry3d> objects = {
      rhomp::poseFromXyzRpy(Eigen::Vector3d(0.5, -0.3, 0.75), Eigen::Vector3d(0.1, 0.2, 0.7))};
  std::vector<int> carried_by = {-1};
};

/// de/dq of `task` against central differences at random configurations. A carried object moves
/// with its link: its pose is recomputed from the link for each perturbed q.
void expectJacobianMatches(const TaskMap& task, TaskFixture& s, bool carried = false) {
  std::mt19937 rng(21);
  rhomp::robot::KinematicsData data = s.robot.createData();
  TaskScratch scratch(s.robot.dof());
  const int hand = s.robot.linkIndex("r_hand_link");
  const Eigen::Isometry3d in_hand = rhomp::poseFromXyzRpy(Eigen::Vector3d(0.02, 0.0, -0.17), Eigen::Vector3d(0.3, 0, 0));
  if (carried) s.carried_by[0] = hand;
  auto evaluate = [&](const Eigen::VectorXd& q, Eigen::VectorXd& e, Eigen::MatrixXd& J) {
    s.robot.calcKinematics(data, q);
    if (carried) s.objects[0] = data.link_pose[hand] * in_hand;
    const TaskContext context{s.robot, data, s.objects, s.carried_by};
    task.calc(context, scratch, e, J);
  };
  const int m = task.dimension(), n = s.robot.dof();
  for (int trial = 0; trial < 4; ++trial) {
    const Eigen::VectorXd q = rhomp::test::randomConfiguration(s.robot, rng, 0.1);
    Eigen::VectorXd e(m), ep(m), em(m);
    Eigen::MatrixXd J(m, n), unused(m, n);
    evaluate(q, e, J);
    for (int i = 0; i < n; ++i) {
      Eigen::VectorXd qp = q, qm = q;
      qp[i] += rhomp::test::kFiniteDifferenceStep;
      qm[i] -= rhomp::test::kFiniteDifferenceStep;
      evaluate(qp, ep, unused);
      evaluate(qm, em, unused);
      const Eigen::VectorXd numeric = (ep - em) / (2 * rhomp::test::kFiniteDifferenceStep);
      EXPECT_LT((J.col(i) - numeric).norm(), 1e-6) << s.robot.jointNames()[i] << " trial " << trial;
    }
  }
  s.carried_by[0] = -1;
}

}  // namespace

TEST(TaskMap, PositionJacobians) {
  TaskFixture s;
  const int hand = s.robot.linkIndex("r_hand_link");
  const Eigen::Vector3d point(0, 0, -0.15), goal(0.1, -0.05, 0.2);
  expectJacobianMatches(PositionTaskMap(hand, point, {FrameRef::Kind::World, -1}, goal), s);
  expectJacobianMatches(PositionTaskMap(hand, point, {FrameRef::Kind::Object, 0}, goal), s);
  expectJacobianMatches(PositionTaskMap(hand, point, {FrameRef::Kind::Link, s.robot.linkIndex("torso_link")}, goal), s);
  expectJacobianMatches(PositionTaskMap(s.robot.linkIndex("l_hand_link"), point, {FrameRef::Kind::Object, 0}, goal), s, true);
}

TEST(TaskMap, PositionOffsetIsInTheReferenceFrame) {
  TaskFixture s;
  rhomp::robot::KinematicsData data = s.robot.createData();
  TaskScratch scratch(s.robot.dof());
  const int hand = s.robot.linkIndex("r_hand_link");
  const PositionTaskMap task(hand, Eigen::Vector3d::Zero(), {FrameRef::Kind::Object, 0}, Eigen::Vector3d(0.1, 0, 0));
  Eigen::VectorXd e(3);
  Eigen::MatrixXd J(3, s.robot.dof());
  task.calc({s.robot, data, s.objects, s.carried_by}, scratch, e, J);
  const Eigen::Vector3d expected =
      s.objects[0].linear().transpose() * (data.link_pose[hand].translation() - s.objects[0].translation()) -
      Eigen::Vector3d(0.1, 0, 0);
  EXPECT_TRUE(e.isApprox(expected, 1e-12));
}

TEST(TaskMap, OrientationJacobians) {
  TaskFixture s;
  const Eigen::Matrix3d goal = rhomp::poseFromXyzRpy(Eigen::Vector3d::Zero(), Eigen::Vector3d(-1.2, 0.3, 1.4)).linear();
  const int hand = s.robot.linkIndex("r_hand_link");
  expectJacobianMatches(OrientationTaskMap(hand, {FrameRef::Kind::World, -1}, goal), s);
  expectJacobianMatches(OrientationTaskMap(hand, {FrameRef::Kind::Link, s.robot.linkIndex("torso_link")}, goal), s);
  expectJacobianMatches(OrientationTaskMap(hand, {FrameRef::Kind::Object, 0}, goal), s);
}

TEST(TaskMap, JointAndGazeJacobians) {
  TaskFixture s;
  expectJacobianMatches(JointTaskMap({s.robot.jointIndex("r_finger_a"), s.robot.jointIndex("r_finger_b")},
                                     Eigen::Vector2d(0.9, 0.9)),
                        s);
  const int head = s.robot.linkIndex("head_link");
  expectJacobianMatches(GazeTaskMap(head, Eigen::Vector3d::UnitX(), {FrameRef::Kind::Object, 0}, Eigen::Vector3d::Zero()), s);
  expectJacobianMatches(GazeTaskMap(head, Eigen::Vector3d::UnitX(), {FrameRef::Kind::Object, 0}, Eigen::Vector3d::Zero()), s, true);
}

TEST(TaskMap, InverseLeftJacobianInvertsTheLeftJacobian) {
  // J_l(phi) = I + (1 - cos t)/t^2 [phi] + (t - sin t)/t^3 [phi]^2
  for (const Eigen::Vector3d& phi : {Eigen::Vector3d(0.3, -0.2, 0.5), Eigen::Vector3d(1e-6, 0, 0), Eigen::Vector3d(2.0, 1.0, -0.5)}) {
    const double t = phi.norm();
    Eigen::Matrix3d P;
    P << 0, -phi.z(), phi.y(), phi.z(), 0, -phi.x(), -phi.y(), phi.x(), 0;
    const double a = t < 1e-4 ? 0.5 : (1 - std::cos(t)) / (t * t), b = t < 1e-4 ? 1.0 / 6.0 : (t - std::sin(t)) / (t * t * t);
    const Eigen::Matrix3d left = Eigen::Matrix3d::Identity() + a * P + b * P * P;
    EXPECT_TRUE((inverseLeftJacobian(phi) * left).isIdentity(1e-9)) << phi.transpose();
  }
}

// ---- second order: dJ/dq_k and the contractions d(J^T v)/dq, d(J w)/dq ----

namespace {

/// Kinematics at q for a fixture whose object 0 is optionally carried by the right hand: its pose
/// is then recomputed as hand pose * fixed offset for every q.
struct Evaluator {
  TaskFixture& s;
  bool carried;
  rhomp::robot::KinematicsData data = s.robot.createData();
  TaskScratch scratch{s.robot.dof()};
  int hand = s.robot.linkIndex("r_hand_link");
  Eigen::Isometry3d in_hand = rhomp::poseFromXyzRpy(Eigen::Vector3d(0.02, 0.0, -0.17), Eigen::Vector3d(0.3, 0, 0));

  Evaluator(TaskFixture& fixture, bool carry) : s(fixture), carried(carry) { s.carried_by[0] = carried ? hand : -1; }
  ~Evaluator() { s.carried_by[0] = -1; }
  TaskContext at(const Eigen::VectorXd& q) {
    s.robot.calcKinematics(data, q);
    if (carried) s.objects[0] = data.link_pose[hand] * in_hand;
    return TaskContext{s.robot, data, s.objects, s.carried_by};
  }
};

/// Largest mismatches of one map at one configuration.
struct Mismatch {
  double derivative = 0;  ///< calcJacobianDerivative vs central differences of J
  double contraction = 0; ///< calcSecondOrder vs contractions of calcJacobianDerivative
  double second_fd = 0;   ///< calcSecondOrder vs central differences of J^T v and J w
  void max(const Mismatch& o) {
    derivative = std::max(derivative, o.derivative);
    contraction = std::max(contraction, o.contraction);
    second_fd = std::max(second_fd, o.second_fd);
  }
};

double relativeError(const Eigen::MatrixXd& analytic, const Eigen::MatrixXd& numeric) {
  return (analytic - numeric).cwiseAbs().maxCoeff() / std::max(1.0, analytic.cwiseAbs().maxCoeff());
}

/// NaN in every work matrix: the maps must not read what an earlier call left there.
void poison(TaskScratch& scratch) {
  scratch.frame.setConstant(NAN);
  scratch.reference_frame.setConstant(NAN);
  scratch.frame_derivative.setConstant(NAN);
  scratch.reference_derivative.setConstant(NAN);
  for (Eigen::Matrix3Xd* m : {&scratch.point, &scratch.reference_point, &scratch.difference, &scratch.jacobian, &scratch.work,
                              &scratch.jacobian_derivative})
    m->setConstant(NAN);
  scratch.coordinates.setConstant(-1);
  scratch.num_coordinates = -1;
}

constexpr double kTolerance = 1e-7;  // on entries of order 1 (relative above 1)

Mismatch checkSecondOrderAt(const TaskMap& task, Evaluator& ev, const Eigen::VectorXd& q, const std::string& label) {
  const int m = task.dimension(), n = ev.s.robot.dof();
  const double h = rhomp::test::kFiniteDifferenceStep;
  std::mt19937 rng(5);
  std::normal_distribution<double> normal;
  const Eigen::VectorXd v = Eigen::VectorXd::NullaryExpr(m, [&] { return normal(rng); });
  const Eigen::VectorXd w = Eigen::VectorXd::NullaryExpr(n, [&] { return normal(rng); });
  Eigen::VectorXd e(m);
  Eigen::MatrixXd Jp(m, n), Jm(m, n), dJ(m, n);
  Eigen::MatrixXd hessian_v = Eigen::MatrixXd::Constant(n, n, NAN), jacobian_w = Eigen::MatrixXd::Constant(m, n, NAN);
  Eigen::MatrixXd hessian_fd(n, n), jacobian_fd(m, n), hessian_from_slices(n, n), jacobian_from_slices(m, n);
  Mismatch result;
  poison(ev.scratch);
  task.calcSecondOrder(ev.at(q), ev.scratch, v, w, hessian_v, jacobian_w);
  for (int k = 0; k < n; ++k) {
    dJ.setConstant(NAN);
    poison(ev.scratch);
    task.calcJacobianDerivative(ev.at(q), ev.scratch, k, dJ);
    hessian_from_slices.col(k) = dJ.transpose() * v;
    jacobian_from_slices.col(k) = dJ * w;
    Eigen::VectorXd qp = q, qm = q;
    qp[k] += h;
    qm[k] -= h;
    task.calc(ev.at(qp), ev.scratch, e, Jp);
    task.calc(ev.at(qm), ev.scratch, e, Jm);
    const Eigen::MatrixXd numeric = (Jp - Jm) / (2 * h);
    const double error = relativeError(dJ, numeric);
    result.derivative = std::max(result.derivative, error);
    EXPECT_LT(error, kTolerance) << label << ": dJ/dq of " << ev.s.robot.jointNames()[k];
    hessian_fd.col(k) = numeric.transpose() * v;
    jacobian_fd.col(k) = numeric * w;
  }
  result.contraction = std::max(relativeError(hessian_v, hessian_from_slices), relativeError(jacobian_w, jacobian_from_slices));
  result.second_fd = std::max(relativeError(hessian_v, hessian_fd), relativeError(jacobian_w, jacobian_fd));
  EXPECT_LT(result.contraction, 1e-12) << label;
  EXPECT_LT(result.second_fd, kTolerance) << label;
  // J = de/dq exactly, so d(J^T v)/dq = sum_i v_i Hess(e_i) is symmetric.
  EXPECT_LT((hessian_v - hessian_v.transpose()).cwiseAbs().maxCoeff(), 1e-10) << label;
  return result;
}

/// checkSecondOrderAt at four random configurations.
Mismatch checkSecondOrder(const TaskMap& task, TaskFixture& s, bool carried, const std::string& label) {
  std::mt19937 rng(33);
  Evaluator ev(s, carried);
  Mismatch worst;
  for (int trial = 0; trial < 4; ++trial)
    worst.max(checkSecondOrderAt(task, ev, rhomp::test::randomConfiguration(s.robot, rng, 0.1), label + " trial " + std::to_string(trial)));
  return worst;
}

void report(const std::string& map, const Mismatch& m) {
  std::cout << "[ second order ] " << map << ": max |dJ - FD| " << m.derivative << ", |contractions - dJ slices| "
            << m.contraction << ", |contractions - FD| " << m.second_fd << "\n";
}

}  // namespace

TEST(TaskMapSecondOrder, InverseLeftJacobianDerivativeMatchesFiniteDifferences) {
  // Both branches of c(t) and c'(t)/t (series below 0.1), and large angles.
  const Eigen::Vector3d u(0.3, -0.7, 0.4);
  const double h = 1e-6;
  for (const double t : {0.0, 1e-7, 1e-3, 0.0999, 0.1001, 0.3, 1.5, 2.5, 3.0}) {
    const Eigen::Vector3d phi = t * Eigen::Vector3d(0.48, -0.6, 0.64);
    const Eigen::Matrix3d numeric = (inverseLeftJacobian(phi + h * u) - inverseLeftJacobian(phi - h * u)) / (2 * h);
    EXPECT_LT((inverseLeftJacobianDerivative(phi, u) - numeric).cwiseAbs().maxCoeff(), 1e-8) << "angle " << t;
  }
  // The branches of c and c'/t agree at the switch.
  const Eigen::Vector3d axis(0.48, -0.6, 0.64);
  const Eigen::Matrix3d below = inverseLeftJacobianDerivative((0.1 - 1e-14) * axis, u);
  const Eigen::Matrix3d above = inverseLeftJacobianDerivative((0.1 + 1e-14) * axis, u);
  EXPECT_LT((below - above).cwiseAbs().maxCoeff(), 1e-14);
}

TEST(TaskMapSecondOrder, Position) {
  TaskFixture s;
  const int hand = s.robot.linkIndex("r_hand_link"), left = s.robot.linkIndex("l_hand_link");
  const Eigen::Vector3d point(0, 0, -0.15), goal(0.1, -0.05, 0.2);
  Mismatch worst;
  worst.max(checkSecondOrder(PositionTaskMap(hand, point, {FrameRef::Kind::World, -1}, goal), s, false, "world"));
  worst.max(checkSecondOrder(PositionTaskMap(hand, point, {FrameRef::Kind::Object, 0}, goal), s, false, "static object"));
  worst.max(checkSecondOrder(PositionTaskMap(hand, point, {FrameRef::Kind::Link, s.robot.linkIndex("torso_link")}, goal), s,
                             false, "torso link"));
  worst.max(checkSecondOrder(PositionTaskMap(left, point, {FrameRef::Kind::Link, hand}, goal), s, false, "other hand"));
  worst.max(checkSecondOrder(PositionTaskMap(left, point, {FrameRef::Kind::Object, 0}, goal), s, true, "carried object"));
  worst.max(checkSecondOrder(PositionTaskMap(hand, point, {FrameRef::Kind::Object, 0}, goal), s, true, "object carried by the task link"));
  report("position", worst);
}

TEST(TaskMapSecondOrder, Orientation) {
  TaskFixture s;
  const Eigen::Matrix3d goal = rhomp::poseFromXyzRpy(Eigen::Vector3d::Zero(), Eigen::Vector3d(-1.2, 0.3, 1.4)).linear();
  const int hand = s.robot.linkIndex("r_hand_link"), left = s.robot.linkIndex("l_hand_link");
  const FrameRef references[4] = {{FrameRef::Kind::World, -1},
                                  {FrameRef::Kind::Object, 0},
                                  {FrameRef::Kind::Link, s.robot.linkIndex("torso_link")},
                                  {FrameRef::Kind::Object, 0}};
  const char* names[4] = {"world", "static object", "torso link", "carried object"};
  Mismatch worst;
  for (int r = 0; r < 4; ++r) {
    const bool carried = r == 3;
    const int link = carried ? left : hand;
    worst.max(checkSecondOrder(OrientationTaskMap(link, references[r], goal), s, carried, names[r]));
    // Goals that put the rotation log at a given angle at each configuration: G = R_ref^T R_L exp(-phi0).
    std::mt19937 rng(71);
    Evaluator ev(s, carried);
    for (const double angle : {1e-7, 1e-3, 2.5}) {
      for (int trial = 0; trial < 3; ++trial) {
        const Eigen::VectorXd q = rhomp::test::randomConfiguration(s.robot, rng, 0.1);
        const TaskContext context = ev.at(q);
        const Eigen::Vector3d axis = Eigen::Vector3d::Random().normalized();
        const Eigen::Matrix3d at_angle = context.framePose(references[r]).linear().transpose() *
                                         s.robot.linkPose(ev.data, link).linear() *
                                         Eigen::AngleAxisd(-angle, axis).toRotationMatrix();
        const OrientationTaskMap task(link, references[r], at_angle);
        Eigen::VectorXd e(3);
        Eigen::MatrixXd J(3, s.robot.dof());
        task.calc(ev.at(q), ev.scratch, e, J);
        EXPECT_NEAR(e.norm(), angle, 1e-9);
        worst.max(checkSecondOrderAt(task, ev, q, std::string(names[r]) + " at angle " + std::to_string(angle)));
      }
    }
  }
  report("orientation", worst);
}

TEST(TaskMapSecondOrder, Joints) {
  TaskFixture s;
  const JointTaskMap task({s.robot.jointIndex("r_finger_a"), s.robot.jointIndex("r_elbow")}, Eigen::Vector2d(0.9, 0.3));
  report("joints", checkSecondOrder(task, s, false, "joints"));
}

TEST(TaskMapSecondOrder, Gaze) {
  TaskFixture s;
  const int head = s.robot.linkIndex("head_link");
  const Eigen::Vector3d axis = Eigen::Vector3d(1.0, 0.2, -0.1).normalized();
  Mismatch worst;
  worst.max(checkSecondOrder(GazeTaskMap(head, axis, {FrameRef::Kind::World, -1}, Eigen::Vector3d(0.6, 0.2, 0.8)), s, false, "world"));
  worst.max(checkSecondOrder(GazeTaskMap(head, axis, {FrameRef::Kind::Object, 0}, Eigen::Vector3d(0.02, 0, 0.05)), s, false,
                             "static object"));
  worst.max(checkSecondOrder(GazeTaskMap(head, axis, {FrameRef::Kind::Link, s.robot.linkIndex("r_hand_link")},
                                         Eigen::Vector3d(0, 0, -0.15)),
                             s, false, "hand link"));
  worst.max(checkSecondOrder(GazeTaskMap(head, axis, {FrameRef::Kind::Object, 0}, Eigen::Vector3d(0.02, 0, 0.05)), s, true,
                             "carried object"));
  report("gaze", worst);
}

TEST(TaskMapSecondOrder, DoesNotAllocate) {
  TaskFixture s;
  const int hand = s.robot.linkIndex("r_hand_link"), head = s.robot.linkIndex("head_link");
  const PositionTaskMap position(hand, Eigen::Vector3d(0, 0, -0.15), {FrameRef::Kind::World, -1}, Eigen::Vector3d::Zero());
  const PositionTaskMap relative(hand, Eigen::Vector3d(0, 0, -0.15), {FrameRef::Kind::Link, s.robot.linkIndex("torso_link")},
                                 Eigen::Vector3d::Zero());
  const OrientationTaskMap orientation(hand, {FrameRef::Kind::Object, 0}, Eigen::Matrix3d::Identity());
  const JointTaskMap joints({s.robot.jointIndex("r_finger_a")}, Eigen::VectorXd::Zero(1));
  const GazeTaskMap gaze(head, Eigen::Vector3d::UnitX(), {FrameRef::Kind::Object, 0}, Eigen::Vector3d::Zero());
  const GazeTaskMap gaze_world(head, Eigen::Vector3d::UnitX(), {FrameRef::Kind::World, -1}, Eigen::Vector3d(0.6, 0.2, 0.8));
  const TaskMap* tasks[6] = {&position, &relative, &orientation, &joints, &gaze, &gaze_world};
  const char* names[6] = {"hand position (world)", "hand position (torso)", "hand orientation (carried object)", "joint",
                          "gaze (carried object)", "gaze (world point)"};
  Evaluator ev(s, true);
  std::mt19937 rng(3);
  const Eigen::VectorXd q = rhomp::test::randomConfiguration(s.robot, rng, 0.1);
  const int n = s.robot.dof();
  const Eigen::VectorXd v = Eigen::VectorXd::Ones(3), w = Eigen::VectorXd::Ones(n);
  Eigen::MatrixXd hessian_v(n, n), jacobian_w(3, n), derivative(3, n);
  const TaskContext context = ev.at(q);
  {  // the counter sees Eigen's heap allocations
    allocations = 0;
    counting = true;
    Eigen::VectorXd probe = Eigen::VectorXd::Constant(n + 64, 1.0);
    counting = false;
    EXPECT_GT(allocations.load(), 0);
    EXPECT_GT(probe.sum(), 0.0);
  }
  for (int t = 0; t < 6; ++t) {
    const int m = tasks[t]->dimension();
    allocations = 0;
    counting = true;
    Eigen::internal::set_is_malloc_allowed(false);
    tasks[t]->calcSecondOrder(context, ev.scratch, v.head(m), w, hessian_v, jacobian_w.topRows(m));
    tasks[t]->calcJacobianDerivative(context, ev.scratch, 0, derivative.topRows(m));
    Eigen::internal::set_is_malloc_allowed(true);
    counting = false;
    EXPECT_EQ(allocations.load(), 0) << names[t];
    EXPECT_TRUE(hessian_v.allFinite() && jacobian_w.topRows(m).allFinite()) << names[t];
    // Rough cost per call, the best of up to 20 batches within 0.1 s (no threshold: the machine is shared).
    double best = INFINITY;
    const auto begin = std::chrono::steady_clock::now();
    for (int batch = 0; batch < 20 && std::chrono::steady_clock::now() - begin < std::chrono::milliseconds(100); ++batch) {
      const int calls = 500;
      const auto start = std::chrono::steady_clock::now();
      for (int i = 0; i < calls; ++i) tasks[t]->calcSecondOrder(context, ev.scratch, v.head(m), w, hessian_v, jacobian_w.topRows(m));
      best = std::min(best, std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - start).count() / calls);
    }
    std::cout << "[ second order ] calcSecondOrder " << names[t] << ": " << best << " us per call\n";
  }
}
