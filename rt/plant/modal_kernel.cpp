// The batched modal step (modal_plant.hpp), compiled for two ISAs.
//
// One body, inlined into a baseline entry point and into one built for AVX2 +
// FMA (GCC/Clang target attribute); ModalPlant picks one at configure from
// the CPU. The target attribute covers the AVX2 entry point and what is
// inlined into it (the body, internal linkage) and nothing else: no inline or
// template function with external linkage is compiled for AVX2, so the linker
// cannot hand AVX2 code to a caller on a CPU without it.
//
// Shape: lanes in chunks of kChunk (the lane stride is padded to a multiple),
// each chunk's accumulator a local array the compiler keeps in vector
// registers; the input and output maps as sparse rows (their exact zeros --
// the x and y planes at standstill -- are skipped without a branch).
#include <cstddef>

#include "rt/plant/modal_plant.hpp"

namespace amb::plant::kernel {

namespace {

constexpr std::size_t kChunk = ModalPlant::kLaneChunk;

// z_new[i][b] = diag[i] z[i][b] + off[i] z[p_i][b] + g[i] + sum_j F[i][j] u[j][b]
// y[r][b]     = yc[r] + sum_i H[r][i] z_new[i][b] + sum_j D[r][j] u[j][b]
// Arrays row-major with the lanes contiguous (stride k.stride).
[[gnu::always_inline]] inline void step_body(const ModalPlant::Kernel& k) noexcept {
  const std::size_t L = static_cast<std::size_t>(k.stride);
  const std::size_t n = static_cast<std::size_t>(k.n), rows = static_cast<std::size_t>(k.rows);
  for (std::size_t c0 = 0; c0 < L; c0 += kChunk) {
    const double* __restrict z = k.z + c0;
    double* __restrict zn = k.zn + c0;
    const double* __restrict u = k.u + c0;
    double* __restrict y = k.y + c0;
    for (std::size_t i = 0; i < n; ++i) {
      const double d = k.diag[i], o = k.off[i], g = k.g[i];
      const double* __restrict zi = z + i * L;
      const double* __restrict zp = z + static_cast<std::size_t>(k.partner[i]) * L;
      double acc[kChunk];
      for (std::size_t b = 0; b < kChunk; ++b) acc[b] = d * zi[b] + o * zp[b] + g;
      for (int e = k.F_ptr[i]; e < k.F_ptr[i + 1]; ++e) {
        const double f = k.F_val[e];
        const double* __restrict uj = u + static_cast<std::size_t>(k.F_col[e]) * L;
        for (std::size_t b = 0; b < kChunk; ++b) acc[b] += f * uj[b];
      }
      for (std::size_t b = 0; b < kChunk; ++b) zn[i * L + b] = acc[b];
    }
    for (std::size_t r = 0; r < rows; ++r) {
      double acc[kChunk];
      for (std::size_t b = 0; b < kChunk; ++b) acc[b] = k.yc[r];
      for (int e = k.H_ptr[r]; e < k.H_ptr[r + 1]; ++e) {
        const double h = k.H_val[e];
        const double* __restrict zi = zn + static_cast<std::size_t>(k.H_col[e]) * L;
        for (std::size_t b = 0; b < kChunk; ++b) acc[b] += h * zi[b];
      }
      for (int e = k.D_ptr[r]; e < k.D_ptr[r + 1]; ++e) {
        const double dj = k.D_val[e];
        const double* __restrict uj = u + static_cast<std::size_t>(k.D_col[e]) * L;
        for (std::size_t b = 0; b < kChunk; ++b) acc[b] += dj * uj[b];
      }
      for (std::size_t b = 0; b < kChunk; ++b) y[r * L + b] = acc[b];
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
