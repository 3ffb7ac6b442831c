#pragma once
// sincos4: the sines and cosines of four angles (rad) in one call, for the hot loops of the glider
// model (flight-path angle, heading and the thermal's phase at every RK4 stage point).
//
// With glibc's vector math library (UPDRAFT_HAVE_LIBMVEC, defined by core/CMakeLists.txt when
// libmvec is found and the build targets the native CPU) and an AVX2 target, the four lanes go
// through libmvec's AVX2 sin and cos (the x86-64 vector function ABI; glibc documents at most
// 4 ulp error, and sampled against std::sin / std::cos the difference is below 4e-16). Otherwise
// each lane calls std::sin and std::cos. The choice is fixed at build time, so a build's results
// are deterministic. About 2.5x faster than two scalar sincos calls on this project's machine.

#if defined(UPDRAFT_HAVE_LIBMVEC) && defined(__AVX2__)
#include <immintrin.h>
extern "C" __m256d _ZGVdN4v_sin(__m256d);
extern "C" __m256d _ZGVdN4v_cos(__m256d);
#else
#include <cmath>
#endif

namespace updraft {

inline void sincos4(const double (&angle)[4], double (&sine)[4], double (&cosine)[4]) {
#if defined(UPDRAFT_HAVE_LIBMVEC) && defined(__AVX2__)
  // Assembled from the four values, not loaded from the array: the callers have just written
  // the array element by element, and a 256-bit load of four separate 64-bit stores cannot be
  // store-forwarded (it waits until they reach the cache).
  const __m256d a = _mm256_set_pd(angle[3], angle[2], angle[1], angle[0]);
  _mm256_storeu_pd(sine, _ZGVdN4v_sin(a));
  _mm256_storeu_pd(cosine, _ZGVdN4v_cos(a));
#else
  for (int i = 0; i < 4; ++i) {
    sine[i] = std::sin(angle[i]);
    cosine[i] = std::cos(angle[i]);
  }
#endif
}

}  // namespace updraft
