// The costates, path and boundary multipliers and the Hamiltonian of a collocation solution from
// the NLP multipliers (conventions and formulas: updraft/core/collocation_multipliers.hpp).

#include "updraft/core/collocation_multipliers.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "collocation_schemes.hpp"

namespace updraft {

double CollocationMultipliers::hamiltonian_spread() const {
  if (hamiltonian.size() == 0) return 0.0;
  return hamiltonian.maxCoeff() - hamiltonian.minCoeff();
}

namespace {

// p at the points from values at the interval midpoints, linear in time between them.
void interpolate_midpoints(const std::vector<double>& tm, const std::vector<Vector>& pm,
                           const Vector& t, Matrix& costate) {
  const int K = static_cast<int>(tm.size());
  for (int j = 0; j < t.size(); ++j) {
    if (K == 1) {
      costate.row(j) = pm[0].transpose();
      continue;
    }
    // The midpoint pair around t_j (the end pairs extrapolate).
    int k = static_cast<int>(std::upper_bound(tm.begin(), tm.end(), t(j)) - tm.begin()) - 1;
    k = std::clamp(k, 0, K - 2);
    const double w = (t(j) - tm[k]) / (tm[k + 1] - tm[k]);
    costate.row(j) = ((1.0 - w) * pm[k] + w * pm[k + 1]).transpose();
  }
}

}  // namespace

CollocationMultipliers recover_multipliers(const Collocation& c, const ConstVectorRef& z,
                                           const ConstVectorRef& lambda) {
  CollocationMultipliers out;
  if (lambda.size() == 0) return out;
  if (lambda.size() != c.num_constraints() || z.size() != c.num_variables())
    throw std::invalid_argument("recover_multipliers: expected " +
                                std::to_string(c.num_constraints()) + " multipliers and " +
                                std::to_string(c.num_variables()) + " variables, got " +
                                std::to_string(lambda.size()) + " and " + std::to_string(z.size()));
  const Ocp& ocp = c.ocp();
  const OcpDimensions& d = ocp.dimensions();
  const int nx = d.nx, nu = d.nu, np = d.np, nb = d.nb, nc = d.nc;
  const int P = c.num_points(), K = c.intervals();
  const double tf = z(c.tf_index());
  out.available = true;
  out.t.resize(P);
  for (int j = 0; j < P; ++j) out.t(j) = c.point_fraction(j) * tf;
  out.costate = Matrix::Zero(P, nx);

  // Defect rows per interval start.
  std::vector<int> row0(K + 1, 0);
  for (int k = 0; k < K; ++k) row0[k + 1] = row0[k] + static_cast<int>(c.scheme(k).a.rows()) * nx;
  auto h_of = [&](int k) { return (c.mesh().breaks[k + 1] - c.mesh().breaks[k]) * tf; };

  switch (c.method()) {
    case CollocationMethod::kTrapezoidal: {
      std::vector<double> tm(K);
      std::vector<Vector> pm(K);
      for (int k = 0; k < K; ++k) {
        tm[k] = 0.5 * (out.t(c.first_point(k)) + out.t(c.first_point(k) + 1));
        pm[k] = -lambda.segment(row0[k], nx);
      }
      interpolate_midpoints(tm, pm, out.t, out.costate);
      break;
    }
    case CollocationMethod::kHermiteSimpson: {
      std::vector<int> count(P, 0);
      for (int k = 0; k < K; ++k) {
        const int j0 = c.first_point(k);
        const Vector nu_k = lambda.segment(row0[k], nx);      // interpolation row
        const Vector pm = -lambda.segment(row0[k] + nx, nx);  // Simpson row
        out.costate.row(j0 + 1) = pm.transpose();
        count[j0 + 1] = 1;
        // p(t_m) -/+ (h/2) p'(t_m) with p'(t_m) = 3 nu / (2 h).
        out.costate.row(j0) += (pm - 0.75 * nu_k).transpose();
        out.costate.row(j0 + 2) += (pm + 0.75 * nu_k).transpose();
        ++count[j0];
        ++count[j0 + 2];
      }
      for (int j = 0; j < P; ++j) out.costate.row(j) /= static_cast<double>(count[j]);
      break;
    }
    case CollocationMethod::kRadau: {
      for (int k = 0; k < K; ++k) {
        const Collocation::Scheme& s = c.scheme(k);
        const int n = static_cast<int>(s.a.rows());
        for (int r = 0; r < n; ++r)
          out.costate.row(c.first_point(k) + r + 1) =
              (-lambda.segment(row0[k] + r * nx, nx) / s.weights(r + 1)).transpose();
        if (k == 0) {
          Vector p0 = Vector::Zero(nx);
          for (int r = 0; r < n; ++r) p0 += s.a(r, 0) * lambda.segment(row0[k] + r * nx, nx);
          out.costate.row(0) = p0.transpose();
        }
      }
      break;
    }
  }

  // Point weights and the path multipliers.
  out.point_weight = Vector::Zero(P);
  for (int k = 0; k < K; ++k) {
    const Collocation::Scheme& s = c.scheme(k);
    for (int q = 0; q < static_cast<int>(s.tau.size()); ++q)
      out.point_weight(c.first_point(k) + q) += h_of(k) * s.weights(q);
  }
  out.path = Matrix::Zero(P, nc);
  for (int j = 0; j < P; ++j) {
    const double w = out.point_weight(j);
    for (int i = 0; i < nc; ++i) {
      const double l = lambda(c.path_row(j) + i);
      out.path(j, i) = w > 0.0 ? l / w : l;
    }
  }
  out.boundary = lambda.segment(c.boundary_row(), nb);
  if (c.options().periodic_controls)
    out.periodic_controls =
        lambda.segment(c.periodic_row(), c.num_constraints() - c.periodic_row());

  // The Hamiltonian at the points.
  const Vector p = z.segment(c.p_offset(), np);
  Vector zs(d.nz()), f(nx);
  out.hamiltonian.resize(P);
  // Radau's U_0 enters no defect and no quadrature (it is free but for bounds and boundary
  // terms): H(0) takes the control extrapolated from the first interval's collocation points.
  Vector u0 = z.segment(c.control_index(0), nu);
  if (c.method() == CollocationMethod::kRadau) {
    const Collocation::Scheme& s = c.scheme(0);
    const std::vector<double> nodes(s.tau.begin() + 1, s.tau.end());
    std::vector<double> l(nodes.size());
    collocation_detail::lagrange_basis(nodes, 0.0, l.data(), nullptr);
    u0.setZero();
    for (std::size_t q = 0; q < nodes.size(); ++q)
      u0 += l[q] * z.segment(c.control_index(static_cast<int>(q) + 1), nu);
  }
  for (int j = 0; j < P; ++j) {
    const auto x = z.segment(c.state_index(j), nx);
    const Vector u = j == 0 ? u0 : Vector(z.segment(c.control_index(j), nu));
    ocp.dynamics(out.t(j), x, u, p, f);
    double H = out.costate.row(j).dot(f.transpose());
    if (ocp.has_running_cost()) {
      zs(0) = out.t(j);
      zs.segment(1, nx) = x;
      zs.segment(1 + nx, nu) = u;
      zs.tail(np) = p;
      H += ocp.running_cost(zs);
    }
    out.hamiltonian(j) = H;
  }

  // -(dPhi/dtf + nu' db/dtf) at the solution.
  const BoundaryLayout L(d);
  Vector zb(d.nzb()), gb(d.nzb());
  zb.segment(L.x0, nx) = z.segment(c.state_index(0), nx);
  zb.segment(L.xf, nx) = z.segment(c.state_index(P - 1), nx);
  zb.segment(L.u0, nu) = z.segment(c.control_index(0), nu);
  zb.segment(L.uf, nu) = z.segment(c.control_index(P - 1), nu);
  zb.segment(L.p, np) = p;
  zb(L.tf) = tf;
  ocp.boundary_cost_gradient(zb, gb);
  double dtf = gb(L.tf);
  if (nb > 0) {
    Vector b(nb);
    Matrix jb(nb, d.nzb());
    ocp.boundary_constraints_jacobian(zb, b, jb);
    dtf += out.boundary.dot(jb.col(L.tf));
  }
  out.hamiltonian_transversality = -dtf;
  const double lo = ocp.info().tf_lower, hi = ocp.info().tf_upper;
  out.tf_free = lo < hi;
  out.tf_at_bound = out.tf_free && (std::abs(tf - lo) <= 1e-9 * std::max(1.0, std::abs(lo)) ||
                                    std::abs(tf - hi) <= 1e-9 * std::max(1.0, std::abs(hi)));
  return out;
}

}  // namespace updraft
