// The Van der Pol oscillator driven to rest, posed from scratch against updraft's Ocp interface
// and solved by Hermite-Simpson collocation with mesh refinement and Ipopt:
//   minimize   J = integral_0^10 (x1^2 + x2^2 + u^2) dt
//   subject to x1' = (1 - x2^2) x1 - x2 + u,  x2' = x1,  x(0) = (0, 1),
//              -1 <= u <= 1,  x1 >= -0.25 (a state bound, active along an arc).
// Writes van_der_pol.dat (t x1 x2 u, the costates p1 p2 and the Hamiltonian H = L + p'f at every
// collocation point: updraft/core/collocation_multipliers.hpp) and van_der_pol.gp into the
// current directory; `gnuplot van_der_pol.gp` draws van_der_pol.png from them. The problem is
// autonomous, so H is constant along the optimum; the example prints its spread.

#include <cstdio>
#include <fstream>
#include <limits>
#include <memory>

#include "updraft/core/autodiff_ocp.hpp"
#include "updraft/core/collocation.hpp"
#include "updraft/solvers/backends.hpp"
#include "updraft/solvers/collocation_nlp.hpp"

namespace {

using namespace updraft;

// The model: states (x1, x2), control u, no parameters, no boundary or path constraints (the
// bounds are in OcpInfo), and a running cost.
struct VanDerPol {
  static constexpr int kNx = 2, kNu = 1, kNp = 0, kNb = 0, kNc = 0;
  static constexpr bool kHasRunningCost = true;
  template <class T>
  void dynamics(const T&, const Vec<T, 2>& x, const Vec<T, 1>& u, const Vec<T, 0>&,
                Vec<T, 2>& xdot) const {
    xdot(0) = (1.0 - x(1) * x(1)) * x(0) - x(1) + u(0);
    xdot(1) = x(0);
  }
  template <class T>
  T running_cost(const T&, const Vec<T, 2>& x, const Vec<T, 1>& u, const Vec<T, 0>&) const {
    return x(0) * x(0) + x(1) * x(1) + u(0) * u(0);
  }
  template <class T>
  T boundary_cost(const BoundaryPoint<T, VanDerPol>&) const {
    return T(0.0);
  }
  template <class T>
  void boundary_constraints(const BoundaryPoint<T, VanDerPol>&, Vec<T, 0>&) const {}
  template <class T>
  void path_constraints(const T&, const Vec<T, 2>&, const Vec<T, 1>&, const Vec<T, 0>&,
                        Vec<T, 0>&) const {}
};

}  // namespace

int main() {
  const double inf = std::numeric_limits<double>::infinity();
  OcpInfo info;
  info.name = "van-der-pol";
  info.state_names = {"x1", "x2"};
  info.control_names = {"u"};
  info.state_bounds = Bounds{Eigen::Vector2d(-0.25, -inf), Eigen::Vector2d(inf, inf)};
  info.initial_state_bounds = Bounds::fixed(Eigen::Vector2d(0.0, 1.0));
  info.control_bounds = Bounds{Vector::Constant(1, -1.0), Vector::Constant(1, 1.0)};
  info.control_rate_bounds = Bounds::unbounded(1);
  info.parameter_bounds = Bounds::unbounded(0);
  info.boundary_bounds = Bounds::unbounded(0);
  info.path_bounds = Bounds::unbounded(0);
  info.tf_lower = info.tf_upper = 10.0;
  const auto ocp = std::make_shared<AutoDiffOcp<VanDerPol>>(VanDerPol{}, info);

  // 20 uniform intervals to start; the guess: the initial state held, u = 0.
  const CollocationMethod method = CollocationMethod::kHermiteSimpson;
  const Collocation mesh0(ocp, method, CollocationMesh::uniform(20, method));
  const Vector t = Vector::LinSpaced(11, 0.0, 10.0);
  Matrix x(11, 2);
  x.col(0).setZero();
  x.col(1).setOnes();
  const Vector z0 = mesh0.guess_from_samples(t, x, Matrix::Zero(11, 1), Vector(), 10.0);

  const auto ipopt = backends::make_nlp_solver("ipopt");
  const MeshRefinementResult r = solve_with_mesh_refinement(mesh0, z0, *ipopt);
  std::printf("%s\n", r.brief_report().c_str());
  for (const MeshIteration& m : r.history)
    std::printf("  %4d intervals  J = %.10f  max error %.1e  %d iterations\n", m.intervals,
                m.objective, m.max_error, m.iterations);
  if (!is_usable(r.result.status) || !r.mesh_converged) return 1;

  const Trajectory traj = r.collocation->trajectory(r.result.solution);
  const CollocationMultipliers& m = r.multipliers;  // Ipopt reports the NLP's multipliers
  if (!m.available) return 1;
  std::printf("Hamiltonian H = L + p'f: %.6f .. %.6f (spread %.1e)\n", m.hamiltonian.minCoeff(),
              m.hamiltonian.maxCoeff(), m.hamiltonian_spread());
  std::ofstream dat("van_der_pol.dat");
  dat << "# t x1 x2 u p1 p2 H\n";
  for (int k = 0; k < traj.t.size(); ++k)
    dat << traj.t(k) << ' ' << traj.x(k, 0) << ' ' << traj.x(k, 1) << ' ' << traj.u(k, 0) << ' '
        << m.costate(k, 0) << ' ' << m.costate(k, 1) << ' ' << m.hamiltonian(k) << '\n';
  std::ofstream gp("van_der_pol.gp");
  gp << "set terminal pngcairo size 900,500\nset output 'van_der_pol.png'\n"
        "set xlabel 't'\nset key outside right\nset grid\n"
        "set title 'Van der Pol oscillator: Hermite-Simpson collocation, refined mesh'\n"
        "plot 'van_der_pol.dat' u 1:2 w l lw 2 t 'x1', '' u 1:3 w l lw 2 t 'x2', "
        "'' u 1:4 w l lw 2 t 'u', -0.25 w l dt 2 t 'x1 >= -0.25', "
        "'' u 1:5 w l dt 3 t 'p1', '' u 1:6 w l dt 3 t 'p2'\n";
  std::printf("wrote van_der_pol.dat (%d points) and van_der_pol.gp\n",
              static_cast<int>(traj.t.size()));
  return 0;
}
