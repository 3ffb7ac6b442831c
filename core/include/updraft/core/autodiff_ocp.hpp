#pragma once
// AutoDiffOcp<Model>: an Ocp whose functions are written once, as templates on the scalar type, and
// differentiated exactly by forward-mode automatic differentiation (first and second order).
//
// A Model is a copyable class with
//   static constexpr int kNx, kNu, kNp, kNb, kNc;         sizes (kNp, kNb, kNc may be 0)
//   template <class T> void dynamics(const T& t, const Vec<T, kNx>& x, const Vec<T, kNu>& u,
//                                    const Vec<T, kNp>& p, Vec<T, kNx>& xdot) const;
//   template <class T> T boundary_cost(const BoundaryPoint<T, Model>& zb) const;
//   template <class T> void boundary_constraints(const BoundaryPoint<T, Model>& zb,
//                                                Vec<T, kNb>& b) const;
//   template <class T> void path_constraints(const T& t, const Vec<T, kNx>& x, const Vec<T, kNu>& u,
//                                            const Vec<T, kNp>& p, Vec<T, kNc>& c) const;
// and optionally
//   static constexpr bool kHasRunningCost = true;
//   template <class T> T running_cost(const T& t, const Vec<T, kNx>& x, const Vec<T, kNu>& u,
//                                     const Vec<T, kNp>& p) const;
//
// A model may also override the first-order dynamics with an analytic Jacobian by deriving from
// AutoDiffOcp<Model> and overriding dynamics_jacobian(); the tests compare the two.

#include <stdexcept>
#include <type_traits>
#include <utility>

#include "updraft/core/autodiff.hpp"
#include "updraft/core/ocp.hpp"

namespace updraft {

template <class T, int N>
using Vec = Eigen::Matrix<T, N, 1>;

// The boundary point zb = [x0, xf, u0, uf, p, tf] unpacked, as a model sees it.
template <class T, class Model>
struct BoundaryPoint {
  Vec<T, Model::kNx> x0;
  Vec<T, Model::kNx> xf;
  Vec<T, Model::kNu> u0;
  Vec<T, Model::kNu> uf;
  Vec<T, Model::kNp> p;
  T tf;
};

namespace detail {
template <class M, class = void>
struct HasRunningCost : std::false_type {};
template <class M>
struct HasRunningCost<M, std::enable_if_t<M::kHasRunningCost>> : std::true_type {};
}  // namespace detail

template <class Model>
class AutoDiffOcp : public Ocp {
 public:
  static constexpr int kNx = Model::kNx;
  static constexpr int kNu = Model::kNu;
  static constexpr int kNp = Model::kNp;
  static constexpr int kNb = Model::kNb;
  static constexpr int kNc = Model::kNc;
  static constexpr int kNz = 1 + kNx + kNu + kNp;
  static constexpr int kNzb = 2 * kNx + 2 * kNu + kNp + 1;
  static constexpr bool kRunning = detail::HasRunningCost<Model>::value;

  AutoDiffOcp(Model model, OcpInfo info) : model_(std::move(model)), info_(std::move(info)) {
    dims_ = OcpDimensions{kNx, kNu, kNp, kNb, kNc};
    info_.validate(dims_);
  }

  const Model& model() const { return model_; }
  const OcpDimensions& dimensions() const override { return dims_; }
  const OcpInfo& info() const override { return info_; }

  void dynamics(double t, const ConstVectorRef& x, const ConstVectorRef& u, const ConstVectorRef& p,
                VectorRef xdot) const override {
    Vec<double, kNx> xd;
    model_.template dynamics<double>(t, x, u, p.template head<kNp>(), xd);
    xdot = xd;
  }

  void dynamics_jacobian(double t, const ConstVectorRef& x, const ConstVectorRef& u,
                         const ConstVectorRef& p, VectorRef xdot, MatrixRef jacobian) const override {
    using J = Jet<kNz>;
    const StagePoint<J> zj = seed<J>(t, x, u, p);
    Vec<J, kNx> fj;
    model_.template dynamics<J>(zj.t, zj.x, zj.u, zj.p, fj);
    for (int i = 0; i < kNx; ++i) {
      xdot(i) = fj(i).value();
      jacobian.row(i) = fj(i).derivatives().transpose();
    }
  }

  void dynamics_hessian(double t, const ConstVectorRef& x, const ConstVectorRef& u,
                        const ConstVectorRef& p, const ConstVectorRef& mu,
                        MatrixRef hessian) const override {
    using J2 = Jet2<kNz>;
    const StagePoint<J2> zj = seed<J2>(t, x, u, p);
    Vec<J2, kNx> fj;
    model_.template dynamics<J2>(zj.t, zj.x, zj.u, zj.p, fj);
    J2 s = make_constant2<kNz>(0.0);
    for (int i = 0; i < kNx; ++i) s += mu(i) * fj(i);
    hessian_of<kNz>(s, hessian);
  }

  bool has_running_cost() const override { return kRunning; }

  double running_cost(const ConstVectorRef& z) const override {
    if constexpr (kRunning) {
      return model_.template running_cost<double>(z(0), z.template segment<kNx>(1),
                                                  z.template segment<kNu>(1 + kNx),
                                                  z.template segment<kNp>(1 + kNx + kNu));
    } else {
      return 0.0;
    }
  }

  double running_cost_gradient(const ConstVectorRef& z, VectorRef gradient) const override {
    if constexpr (kRunning) {
      using J = Jet<kNz>;
      const StagePoint<J> zj = seed<J>(z);
      const J l = model_.template running_cost<J>(zj.t, zj.x, zj.u, zj.p);
      gradient = l.derivatives();
      return l.value();
    } else {
      gradient.setZero();
      return 0.0;
    }
  }

  void running_cost_hessian(const ConstVectorRef& z, MatrixRef hessian) const override {
    if constexpr (kRunning) {
      using J2 = Jet2<kNz>;
      const StagePoint<J2> zj = seed<J2>(z);
      const J2 l = model_.template running_cost<J2>(zj.t, zj.x, zj.u, zj.p);
      hessian_of<kNz>(l, hessian);
    } else {
      hessian.setZero();
    }
  }

  double boundary_cost(const ConstVectorRef& zb) const override {
    return model_.template boundary_cost<double>(unpack<double>(zb));
  }

  double boundary_cost_gradient(const ConstVectorRef& zb, VectorRef gradient) const override {
    using J = Jet<kNzb>;
    const J c = model_.template boundary_cost<J>(unpack<J>(seed_vector1<kNzb>(zb)));
    gradient = c.derivatives();
    return c.value();
  }

  void boundary_cost_hessian(const ConstVectorRef& zb, MatrixRef hessian) const override {
    using J2 = Jet2<kNzb>;
    const J2 c = model_.template boundary_cost<J2>(unpack<J2>(seed_vector2<kNzb>(zb)));
    hessian_of<kNzb>(c, hessian);
  }

  void boundary_constraints(const ConstVectorRef& zb, VectorRef b) const override {
    Vec<double, kNb> out;
    model_.template boundary_constraints<double>(unpack<double>(zb), out);
    b = out;
  }

  void boundary_constraints_jacobian(const ConstVectorRef& zb, VectorRef b,
                                     MatrixRef jacobian) const override {
    using J = Jet<kNzb>;
    Vec<J, kNb> out;
    model_.template boundary_constraints<J>(unpack<J>(seed_vector1<kNzb>(zb)), out);
    for (int i = 0; i < kNb; ++i) {
      b(i) = out(i).value();
      jacobian.row(i) = out(i).derivatives().transpose();
    }
  }

  void boundary_constraints_hessian(const ConstVectorRef& zb, const ConstVectorRef& mu,
                                    MatrixRef hessian) const override {
    using J2 = Jet2<kNzb>;
    Vec<J2, kNb> out;
    model_.template boundary_constraints<J2>(unpack<J2>(seed_vector2<kNzb>(zb)), out);
    J2 s = make_constant2<kNzb>(0.0);
    for (int i = 0; i < kNb; ++i) s += mu(i) * out(i);
    hessian_of<kNzb>(s, hessian);
  }

  void path_constraints(const ConstVectorRef& z, VectorRef c) const override {
    if constexpr (kNc > 0) {
      Vec<double, kNc> out;
      model_.template path_constraints<double>(z(0), z.template segment<kNx>(1),
                                               z.template segment<kNu>(1 + kNx),
                                               z.template segment<kNp>(1 + kNx + kNu), out);
      c = out;
    }
  }

  void path_constraints_jacobian(const ConstVectorRef& z, VectorRef c,
                                 MatrixRef jacobian) const override {
    if constexpr (kNc > 0) {
      using J = Jet<kNz>;
      const StagePoint<J> zj = seed<J>(z);
      Vec<J, kNc> out;
      model_.template path_constraints<J>(zj.t, zj.x, zj.u, zj.p, out);
      for (int i = 0; i < kNc; ++i) {
        c(i) = out(i).value();
        jacobian.row(i) = out(i).derivatives().transpose();
      }
    }
  }

  void path_constraints_hessian(const ConstVectorRef& z, const ConstVectorRef& mu,
                                MatrixRef hessian) const override {
    if constexpr (kNc > 0) {
      using J2 = Jet2<kNz>;
      const StagePoint<J2> zj = seed<J2>(z);
      Vec<J2, kNc> out;
      model_.template path_constraints<J2>(zj.t, zj.x, zj.u, zj.p, out);
      J2 s = make_constant2<kNz>(0.0);
      for (int i = 0; i < kNc; ++i) s += mu(i) * out(i);
      hessian_of<kNz>(s, hessian);
    } else {
      hessian.setZero();
    }
  }

 private:
  // A stage point z = [t, x, u, p] as the kNz variables of J (Jet or Jet2 of kNz).
  template <class J>
  struct StagePoint {
    J t;
    Vec<J, kNx> x;
    Vec<J, kNu> u;
    Vec<J, kNp> p;
  };

  template <class J>
  static J variable(double value, int i) {
    if constexpr (std::is_same_v<J, Jet<kNz>>) {
      return make_variable<kNz>(value, i);
    } else {
      return make_variable2<kNz>(value, i);
    }
  }

  template <class J, class X, class U, class P>
  static StagePoint<J> seed(double t, const X& x, const U& u, const P& p) {
    StagePoint<J> s;
    s.t = variable<J>(t, 0);
    for (int i = 0; i < kNx; ++i) s.x(i) = variable<J>(x(i), 1 + i);
    for (int i = 0; i < kNu; ++i) s.u(i) = variable<J>(u(i), 1 + kNx + i);
    for (int i = 0; i < kNp; ++i) s.p(i) = variable<J>(p(i), 1 + kNx + kNu + i);
    return s;
  }

  template <class J>
  static StagePoint<J> seed(const ConstVectorRef& z) {
    return seed<J>(z(0), z.template segment<kNx>(1), z.template segment<kNu>(1 + kNx),
                   z.template segment<kNp>(1 + kNx + kNu));
  }

  template <int N>
  static Vec<Jet<N>, N> seed_vector1(const ConstVectorRef& v) {
    Vec<Jet<N>, N> out;
    for (int i = 0; i < N; ++i) out(i) = make_variable<N>(v(i), i);
    return out;
  }

  template <int N>
  static Vec<Jet2<N>, N> seed_vector2(const ConstVectorRef& v) {
    Vec<Jet2<N>, N> out;
    for (int i = 0; i < N; ++i) out(i) = make_variable2<N>(v(i), i);
    return out;
  }

  template <class T, class V>
  static BoundaryPoint<T, Model> unpack(const V& zb) {
    BoundaryPoint<T, Model> b;
    b.x0 = zb.template segment<kNx>(0).template cast<T>();
    b.xf = zb.template segment<kNx>(kNx).template cast<T>();
    b.u0 = zb.template segment<kNu>(2 * kNx).template cast<T>();
    b.uf = zb.template segment<kNu>(2 * kNx + kNu).template cast<T>();
    b.p = zb.template segment<kNp>(2 * kNx + 2 * kNu).template cast<T>();
    b.tf = T(zb(kNzb - 1));
    return b;
  }

  Model model_;
  OcpInfo info_;
  OcpDimensions dims_;
};

}  // namespace updraft
