#pragma once
// The lane instantiation of glider_step_kernel.hpp: eight RK4 steps at once, one per AVX-512
// lane (UPDRAFT_HAVE_GLIDER_LANES when GCC builds for AVX-512 with libmvec: the kernel's selects
// are GCC's vector conditionals).

#include "updraft/problems/glider_step_kernel.hpp"

namespace updraft::lanes {
// Lane l of a kernel value, for code written for both instantiations (a double is one lane).
inline double get(double v, int) { return v; }
inline void set(double& v, int, double x) { v = x; }
constexpr int lanes_of(double) { return 1; }
}  // namespace updraft::lanes

#if defined(__AVX512F__) && defined(UPDRAFT_HAVE_LIBMVEC) && defined(__GNUC__) && \
    !defined(__clang__)
#define UPDRAFT_HAVE_GLIDER_LANES 1
#include <immintrin.h>

namespace updraft::lanes {

constexpr int kLanes = 8;
// Eight doubles (GCC's vector type: +, -, *, / and comparisons act lane by lane; the same type
// as __m512d without its may_alias attribute, which a template argument would drop).
typedef double D __attribute__((vector_size(64)));
inline double get(const D& v, int l) { return v[l]; }
inline void set(D& v, int l, double x) { v[l] = x; }
constexpr int lanes_of(const D&) { return kLanes; }

}  // namespace updraft::lanes

namespace updraft {
extern template class GliderPointKernel<lanes::D>;
extern template void step_kernel_forward<lanes::D>(const GliderParameters&, const WindField&,
                                                   double, int, const lanes::D (&)[6],
                                                   const lanes::D (&)[2],
                                                   StepKernelForward<lanes::D>&);
extern template void step_kernel_hessian<lanes::D>(double, int, const StepKernelForward<lanes::D>&,
                                                   const lanes::D (&)[6], lanes::D (&)[8][8]);
}  // namespace updraft

#endif
