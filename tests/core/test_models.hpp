#pragma once
// Small nonlinear OCPs that exercise every part of the interface (time dependence, static
// parameters, running cost, boundary and path constraints) for derivative tests.

#include <memory>

#include "updraft/core/autodiff_ocp.hpp"

namespace updraft::testing {

struct CoupledModel {
  static constexpr int kNx = 3, kNu = 2, kNp = 1, kNb = 2, kNc = 1;
  static constexpr bool kHasRunningCost = true;

  template <class T>
  void dynamics(const T& t, const Vec<T, 3>& x, const Vec<T, 2>& u, const Vec<T, 1>& p,
                Vec<T, 3>& xdot) const {
    using std::cos;
    using std::exp;
    using std::sin;
    xdot(0) = x(1) * cos(u(0)) + p(0) * sin(t);
    xdot(1) = -x(0) * x(2) + u(1) * u(1) - 0.3 * x(1);
    xdot(2) = exp(-0.1 * x(2)) * u(0) * x(1) + t * x(0) * p(0);
  }
  template <class T>
  T running_cost(const T& t, const Vec<T, 3>& x, const Vec<T, 2>& u, const Vec<T, 1>& p) const {
    using std::sin;
    return 0.5 * (x(0) * x(0) + u(0) * u(0)) + u(1) * x(1) * p(0) + 0.1 * sin(t) * x(2);
  }
  template <class T>
  T boundary_cost(const BoundaryPoint<T, CoupledModel>& z) const {
    return z.xf(0) * z.xf(0) + z.xf(1) * z.tf + z.x0(0) * z.uf(1) + z.u0(0) * z.p(0);
  }
  template <class T>
  void boundary_constraints(const BoundaryPoint<T, CoupledModel>& z, Vec<T, 2>& b) const {
    b(0) = z.xf(0) - z.x0(0);
    b(1) = z.xf(1) * z.xf(2) - z.p(0) * z.tf + z.uf(0) * z.u0(1);
  }
  template <class T>
  void path_constraints(const T& t, const Vec<T, 3>& x, const Vec<T, 2>& u, const Vec<T, 1>& p,
                        Vec<T, 1>& c) const {
    using std::sin;
    c(0) = x(0) * u(1) + sin(x(2)) + t * p(0);
  }
};

inline OcpInfo coupled_info(bool free_tf = true) {
  OcpInfo info;
  info.name = "coupled";
  info.state_names = {"a", "b", "c"};
  info.control_names = {"u", "v"};
  info.parameter_names = {"p"};
  info.state_bounds = Bounds::unbounded(3);
  info.initial_state_bounds = Bounds::unbounded(3);
  info.initial_state_bounds.lower(1) = info.initial_state_bounds.upper(1) = 0.4;  // fixed
  info.control_bounds = Bounds::unbounded(2);
  info.control_rate_bounds = Bounds::unbounded(2);
  info.parameter_bounds = Bounds{Vector::Constant(1, -2.0), Vector::Constant(1, 2.0)};
  info.boundary_bounds = Bounds{Vector::Zero(2), Vector::Zero(2)};
  info.path_bounds = Bounds{Vector::Constant(1, -1.0), Vector::Constant(1, 1.0)};
  info.tf_lower = free_tf ? 0.5 : 1.7;
  info.tf_upper = free_tf ? 3.0 : 1.7;
  return info;
}

inline std::shared_ptr<const AutoDiffOcp<CoupledModel>> make_coupled(bool free_tf = true) {
  return std::make_shared<AutoDiffOcp<CoupledModel>>(CoupledModel{}, coupled_info(free_tf));
}

}  // namespace updraft::testing
