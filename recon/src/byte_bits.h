// 64 mask bytes as 64 bits, bit b set where byte b is non-zero (internal to
// recon/src): the silhouette pyramids pack mask rows and marching cubes packs
// occupancy rows with it. AVX2 takes 32 bytes per compare, SSE2 16; callers
// pick AVX2 at run time and call it from their own target("avx2") loops.
#pragma once
#include <cstdint>

#if defined(__x86_64__)
#include <emmintrin.h>
#include <immintrin.h>
#endif

namespace dome::recon::detail {

#if defined(__GNUC__) && defined(__x86_64__)
#define DOME_RECON_BYTE_BITS_AVX2 1
__attribute__((target("avx2"), always_inline)) inline uint64_t nonzeroBits64Avx2(const uint8_t* p) {
  const __m256i zero = _mm256_setzero_si256();
  const uint64_t lo = uint32_t(
      _mm256_movemask_epi8(_mm256_cmpeq_epi8(_mm256_loadu_si256(reinterpret_cast<const __m256i*>(p)), zero)));
  const uint64_t hi = uint32_t(
      _mm256_movemask_epi8(_mm256_cmpeq_epi8(_mm256_loadu_si256(reinterpret_cast<const __m256i*>(p + 32)), zero)));
  return ~(lo | hi << 32);
}
#endif

#if defined(__SSE2__)
inline uint64_t nonzeroBits64Sse2(const uint8_t* p) {
  const __m128i zero = _mm_setzero_si128();
  uint64_t zeroBytes = 0;
  for (int q = 0; q < 4; ++q)
    zeroBytes |= uint64_t(uint32_t(_mm_movemask_epi8(
                     _mm_cmpeq_epi8(_mm_loadu_si128(reinterpret_cast<const __m128i*>(p + 16 * q)), zero))))
                 << (16 * q);
  return ~zeroBytes;
}
#endif

}  // namespace dome::recon::detail
