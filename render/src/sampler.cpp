#include "dome/render/sampler.h"

#include <algorithm>

namespace dome::render {

uint32_t reverseBits32(uint32_t v) {
  v = __builtin_bswap32(v);  // bytes, then bits within them
  v = ((v >> 1) & 0x55555555u) | ((v & 0x55555555u) << 1);
  v = ((v >> 2) & 0x33333333u) | ((v & 0x33333333u) << 2);
  return ((v >> 4) & 0x0F0F0F0Fu) | ((v & 0x0F0F0F0Fu) << 4);
}

namespace {

// Laine-Karras style permutation: each bit depends only on the bits below it,
// so on bit-reversed values it is a nested (Owen) scramble. Constants: Burley 2020.
uint32_t laineKarras(uint32_t x, uint32_t seed) {
  x += seed;
  x ^= x * 0x6c50b47cu;
  x ^= x * 0xb82f1e52u;
  x ^= x * 0xc7afe638u;
  x ^= x * 0x8d22f6e6u;
  return x;
}

inline float toFloat(uint32_t v) { return std::min(float(v >> 8) * 0x1p-24f, 0x1.fffffep-1f); }

}  // namespace

uint32_t nestedUniformScramble(uint32_t v, uint32_t seed) { return reverseBits32(laineKarras(reverseBits32(v), seed)); }

uint32_t sobolDimension0(uint32_t index) { return reverseBits32(index); }

namespace {
// Direction numbers of the second Sobol dimension: v_0 = 2^31, v_k = v_{k-1} ^ (v_{k-1} >> 1).
struct SobolDirections1 {
  uint32_t v[32];
  SobolDirections1() {
    v[0] = 1u << 31;
    for (int k = 1; k < 32; ++k) v[k] = v[k - 1] ^ (v[k - 1] >> 1);
  }
};
const SobolDirections1 kSobol1;
}  // namespace

uint32_t sobolDimension1(uint32_t index) {
  uint32_t r = 0;
  for (; index; index &= index - 1) r ^= kSobol1.v[__builtin_ctz(index)];  // one step per set bit
  return r;
}

float SobolSampler::get1D() {
  uint64_t h = mixBits(key_ ^ (uint64_t(dimension_++) * 0x9E3779B97F4A7C15ULL));
  uint32_t i = nestedUniformScramble(index_, uint32_t(h));
  return toFloat(nestedUniformScramble(sobolDimension0(i), uint32_t(h >> 32)));
}

Vec2 SobolSampler::get2D() {
  uint64_t h = mixBits(key_ ^ (uint64_t(dimension_++) * 0x9E3779B97F4A7C15ULL));
  uint64_t h2 = mixBits(h + 0x632BE59BD9B4E019ULL);
  uint32_t i = nestedUniformScramble(index_, uint32_t(h));
  return {toFloat(nestedUniformScramble(sobolDimension0(i), uint32_t(h >> 32))),
          toFloat(nestedUniformScramble(sobolDimension1(i), uint32_t(h2)))};
}

}  // namespace dome::render
