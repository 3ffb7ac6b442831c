#pragma once
// The glider's RK4 step with exact first and second derivatives (GliderStepModel's analytic
// path, receding_horizon.hpp), written once for a scalar type T: T = double is one step; with an
// AVX-512 build the same code runs on eight steps at once, one per SIMD lane (T = __m512d, the
// receding-horizon problem's batched linearization, SoaringStageProblem::dynamics_forward_batch).
// Every lane equals the one-step result to the last bit (tested): the code is the same, and it is
// compiled, where the lanes are built, so that every rounding is the one written (no implicit
// fusion of products into sums: problems/CMakeLists.txt). On eight lanes a step costs about a
// fifth of one step on double (`sqp_bench --benchmark_filter='StepHessian$|StepKernel'`).
//
// The point derivatives are those of GliderPointDerivatives (glider.hpp, derivation in
// glider.cpp): f, its Jacobian and the Hessian of mu' f, with the wind's derivatives from the
// analytic fast paths (cosine thermals with exp(f rg^2) decay, wind gradients, uniform wind) and,
// for any other component, from one HyperDual<3> pass per point, as there.
//
// Units: SI, radians. No allocation; every member is written before it is read.

#include "updraft/problems/glider.hpp"
#include "updraft/problems/wind.hpp"

namespace updraft {

// f, its Jacobian with respect to z = [t, x, u] (column 0 zero: steady wind) and, after
// evaluate(), the Hessian of mu' f with respect to [x, u] for any mu.
template <class T>
class GliderPointKernel {
 public:
  void evaluate(const GliderParameters& g, const WindField& wind, const T (&x)[6], const T (&u)[2],
                T cos_bank, T sin_bank);
  void hessian_xu(const T (&mu)[6], T (&h)[8][8]) const;
  const T (&xdot() const)[6] { return xdot_; }
  const T (&jacobian() const)[6][9] { return jac_; }

 private:
  T v_, cg_, sg_, cp_, sp_, cphi_, sphi_, cl_;
  double c0_, k_, cd0_, gr_;
  T e_[3], e_g_[3], e_p_[3], b_[3], rdot_[3], m_[3], je_[3], jeg_[3], jep_[3];
  T jw_[3][3], wg_[3][3];  // [row][column]
  T w2_[3][6];
  T j1_[3][3][3];
  T j2_[3][3][6];
  T dm_r_[3][3];
  T xdot_[6];
  T jac_[6][9];
};

// The forward sweep of one RK4 step of dt with `substeps` sub-steps (at most kMaxSubsteps) and
// constant control: every stage point with its derivatives and its sensitivity d X_s / d[x, u],
// x_next and the step's Jacobian [A B].
template <class T>
struct StepKernelForward {
  static constexpr int kMaxSubsteps = 4;
  GliderPointKernel<T> points[4 * kMaxSubsteps];
  T point_sensitivity[4 * kMaxSubsteps][6][8];
  T x_next[6];
  T step_jacobian[6][8];
};

template <class T>
void step_kernel_forward(const GliderParameters& g, const WindField& wind, double dt, int substeps,
                         const T (&x)[6], const T (&u)[2], StepKernelForward<T>& f);
// The Hessian (variables [x, u]) of lambda' x_next by the RK4 second-order adjoint.
template <class T>
void step_kernel_hessian(double dt, int substeps, const StepKernelForward<T>& f,
                         const T (&lambda)[6], T (&hessian)[8][8]);

extern template class GliderPointKernel<double>;
extern template void step_kernel_forward<double>(const GliderParameters&, const WindField&, double,
                                                 int, const double (&)[6], const double (&)[2],
                                                 StepKernelForward<double>&);
extern template void step_kernel_hessian<double>(double, int, const StepKernelForward<double>&,
                                                 const double (&)[6], double (&)[8][8]);

}  // namespace updraft
