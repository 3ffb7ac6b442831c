#pragma once
// Random linear-quadratic problems with the exact optimum of their transcription:
//   minimize   xf' Qf xf / 2 + integral_0^tf (x' Q x + u' R u) / 2 dt
//   subject to x' = A x + B u, x(0) = x0 fixed, tf fixed, |u_i| <= control_bound,
// with piecewise-constant controls, one value per RK4 step. The RK4 step of a linear system with
// the control held constant is linear, x_{k+1} = Ad x_k + Bd u_k, and the RK4 quadrature of the
// quadratic running cost is a quadratic form q_k = [x; u]' M [x; u] / 2, so the transcribed NLP is
// exactly a discrete LQ problem; its optimum J* = x0' P_0 x0 / 2 comes from the discrete Riccati
// recursion (Anderson & Moore, Optimal Control: Linear Quadratic Methods, 1990, ch. 2). Ad, Bd
// and M are taken from StagewiseDynamics (exact for this quadratic model). The bound on u is
// inactive at the optimum for the generated sizes (checked by the tests); it exists only so that
// global methods get a finite box.

#include <Eigen/Cholesky>
#include <random>

#include "updraft/core/autodiff_ocp.hpp"
#include "updraft/core/stagewise.hpp"
#include "updraft/problems/reference/reference_problem.hpp"

namespace updraft::reference {

struct LinearQuadraticModel : NoPathConstraints {
  static constexpr int kNx = 3, kNu = 2, kNp = 0, kNb = 0, kNc = 0;
  static constexpr bool kHasRunningCost = true;
  Eigen::Matrix3d a, q, qf;
  Eigen::Matrix<double, 3, 2> b;
  Eigen::Matrix2d r;

  template <class T>
  void dynamics(const T&, const Vec<T, 3>& x, const Vec<T, 2>& u, const Vec<T, 0>&,
                Vec<T, 3>& xdot) const {
    for (int i = 0; i < 3; ++i) {
      xdot(i) = a(i, 0) * x(0) + a(i, 1) * x(1) + a(i, 2) * x(2) + b(i, 0) * u(0) + b(i, 1) * u(1);
    }
  }
  template <class T, int N, class M>
  static T quadratic(const M& m, const Vec<T, N>& v) {
    T s = T(0.0);
    for (int i = 0; i < N; ++i)
      for (int j = 0; j < N; ++j) s += m(i, j) * v(i) * v(j);
    return s;
  }
  template <class T>
  T running_cost(const T&, const Vec<T, 3>& x, const Vec<T, 2>& u, const Vec<T, 0>&) const {
    return 0.5 * (quadratic<T, 3>(q, x) + quadratic<T, 2>(r, u));
  }
  template <class T>
  T boundary_cost(const BoundaryPoint<T, LinearQuadraticModel>& z) const {
    return 0.5 * quadratic<T, 3>(qf, z.xf);
  }
  template <class T>
  void boundary_constraints(const BoundaryPoint<T, LinearQuadraticModel>&, Vec<T, 0>&) const {}
};

// The exact optimum of the transcription (see above) for the OCP built by linear_quadratic().
inline double linear_quadratic_riccati(const std::shared_ptr<const Ocp>& ocp, int steps,
                                       const Vector& x0, const Matrix& qf) {
  const double tf = ocp->info().tf_lower;
  StagewiseDynamics stages(ocp, steps, tf, Vector());
  auto ws = stages.make_workspace();
  const int nx = 3, nu = 2;
  Matrix p = qf;
  const Vector zx = Vector::Zero(nx), zu = Vector::Zero(nu);
  for (int k = steps - 1; k >= 0; --k) {
    StageDerivatives d;
    stages.linearize(k, zx, zu, d, ws);
    StageHessian h;
    stages.hessian(k, zx, zu, Vector::Zero(nx), 1.0, h, ws);
    const Matrix huu = h.uu + d.b.transpose() * p * d.b;
    const Matrix hux = h.ux + d.b.transpose() * p * d.a;
    const Matrix hxx = h.xx + d.a.transpose() * p * d.a;
    p = hxx - hux.transpose() * huu.ldlt().solve(hux);
    p = 0.5 * (p + p.transpose()).eval();
  }
  return 0.5 * x0.dot(p * x0);
}

// A random stabilizable LQ problem from `seed`: A with N(0, 0.5^2) entries, B with N(0, 1),
// Q = M M' / 3 + 0.1 I, R = I + N N' / 4, Qf = Q, x0 with N(0, 1) entries, tf = 2.
inline ReferenceProblem linear_quadratic(int steps, unsigned seed, double control_bound = 50.0) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  auto random = [&](int r, int c, double scale) {
    Matrix m(r, c);
    for (int i = 0; i < r; ++i)
      for (int j = 0; j < c; ++j) m(i, j) = scale * normal(rng);
    return m;
  };
  LinearQuadraticModel model;
  model.a = random(3, 3, 0.5);
  model.b = random(3, 2, 1.0);
  const Matrix m = random(3, 3, 1.0);
  model.q = m * m.transpose() / 3.0 + 0.1 * Matrix::Identity(3, 3);
  const Matrix nn = random(2, 2, 1.0);
  model.r = Matrix::Identity(2, 2) + nn * nn.transpose() / 4.0;
  model.qf = model.q;
  const Vector x0 = random(3, 1, 1.0);

  OcpInfo info = reference_info("lq-" + std::to_string(seed), {"x1", "x2", "x3"}, {"u1", "u2"});
  info.initial_state_bounds = Bounds::fixed(x0);
  info.control_bounds =
      Bounds{Vector::Constant(2, -control_bound), Vector::Constant(2, control_bound)};
  info.tf_lower = info.tf_upper = 2.0;
  ReferenceProblem p = reference_problem(model, info, steps);
  p.single_shooting_guess = Vector::Zero(2 * steps);
  p.reference_objective = linear_quadratic_riccati(p.ocp, steps, x0, model.qf);
  p.relative_tolerance = 1e-8;
  p.reference_kind = "exact discrete optimum (Riccati of the RK4 step)";
  p.reference_is_continuous = false;
  p.source = "Anderson & Moore, Optimal Control: Linear Quadratic Methods (1990), ch. 2";
  return p;
}

}  // namespace updraft::reference
