// The batched modal step (modal_plant.hpp), compiled for two ISAs.
//
// One body, inlined into a baseline entry point and into one built for AVX2 +
// FMA (GCC/Clang target attribute); ModalPlant picks one at configure from
// the CPU. The target attribute covers the AVX2 entry point and what is
// inlined into it (the body, internal linkage) and nothing else: no inline or
// template function with external linkage is compiled for AVX2, so the linker
// cannot hand AVX2 code to a caller on a CPU without it. Plain loops over raw
// arrays, which the compiler vectorises over the lanes.
#include <cstddef>

#include "rt/plant/modal_plant.hpp"

namespace amb::plant::kernel {

namespace {

// z_new[i][b] = diag[i] z[i][b] + off[i] z[p_i][b] + g[i] + sum_j F[i][j] u[j][b]
// y[r][b]     = yc[r] + sum_i H[r][i] z_new[i][b] + sum_j D[r][j] u[j][b]
// Arrays row-major with the lanes contiguous (stride L).
[[gnu::always_inline]] inline void step_body(const ModalPlant::Kernel& k) noexcept {
  const std::size_t L = static_cast<std::size_t>(k.lanes);
  const std::size_t n = static_cast<std::size_t>(k.n), nu = static_cast<std::size_t>(k.nu);
  const std::size_t rows = static_cast<std::size_t>(k.rows);
  const double* __restrict z = k.z;
  double* __restrict zn = k.zn;
  const double* __restrict u = k.u;
  double* __restrict y = k.y;
  for (std::size_t i = 0; i < n; ++i) {
    const double d = k.diag[i], o = k.off[i], g = k.g[i];
    const double* __restrict zi = z + i * L;
    const double* __restrict zp = z + static_cast<std::size_t>(k.partner[i]) * L;
    double* __restrict out = zn + i * L;
    for (std::size_t b = 0; b < L; ++b) out[b] = d * zi[b] + o * zp[b] + g;
    const double* __restrict Fi = k.F + i * nu;
    for (std::size_t j = 0; j < nu; ++j) {
      const double f = Fi[j];
      if (f == 0.0) continue;
      const double* __restrict uj = u + j * L;
      for (std::size_t b = 0; b < L; ++b) out[b] += f * uj[b];
    }
  }
  for (std::size_t r = 0; r < rows; ++r) {
    double* __restrict yr = y + r * L;
    const double c = k.yc[r];
    for (std::size_t b = 0; b < L; ++b) yr[b] = c;
    const double* __restrict Hr = k.H + r * n;
    for (std::size_t i = 0; i < n; ++i) {
      const double h = Hr[i];
      if (h == 0.0) continue;
      const double* __restrict zi = zn + i * L;
      for (std::size_t b = 0; b < L; ++b) yr[b] += h * zi[b];
    }
    const double* __restrict Dr = k.D + r * nu;
    for (std::size_t j = 0; j < nu; ++j) {
      const double dj = Dr[j];
      if (dj == 0.0) continue;
      const double* __restrict uj = u + j * L;
      for (std::size_t b = 0; b < L; ++b) yr[b] += dj * uj[b];
    }
  }
}

}  // namespace

void step_generic(const ModalPlant::Kernel& k) noexcept { step_body(k); }

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
[[gnu::target("avx2,fma")]] void step_avx2(const ModalPlant::Kernel& k) noexcept { step_body(k); }
bool avx2_available() noexcept {
  __builtin_cpu_init();
  return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
}
#else
void step_avx2(const ModalPlant::Kernel& k) noexcept { step_body(k); }
bool avx2_available() noexcept { return false; }
#endif

}  // namespace amb::plant::kernel
