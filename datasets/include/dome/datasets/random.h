// Deterministic random numbers: PCG32 (O'Neill 2014) streams seeded from a
// hash of (seed, index...), so results do not depend on thread scheduling.
#pragma once
#include <cstdint>

namespace dome {

inline uint64_t mixBits(uint64_t v) {  // splitmix64 finaliser
  v ^= v >> 31;
  v *= 0x7fb5d329728ea185ULL;
  v ^= v >> 27;
  v *= 0x81dadef4bc2dd44dULL;
  v ^= v >> 33;
  return v;
}

inline uint64_t hashSeed(uint64_t a, uint64_t b = 0, uint64_t c = 0) {
  return mixBits(a * 0x9E3779B97F4A7C15ULL ^ mixBits(b + 0x632BE59BD9B4E019ULL) ^
                 mixBits(c + 0x85157AF5ULL) * 3);
}

class Rng {
 public:
  explicit Rng(uint64_t seed = 0, uint64_t stream = 0) { setSequence(seed, stream); }
  void setSequence(uint64_t seed, uint64_t stream) {
    state_ = 0;
    inc_ = (mixBits(stream) << 1u) | 1u;
    nextU32();
    state_ += mixBits(seed);
    nextU32();
  }
  uint32_t nextU32() {
    uint64_t old = state_;
    state_ = old * 0x5851f42d4c957f2dULL + inc_;
    uint32_t xorshifted = uint32_t(((old >> 18u) ^ old) >> 27u);
    uint32_t rot = uint32_t(old >> 59u);
    return (xorshifted >> rot) | (xorshifted << ((~rot + 1u) & 31));
  }
  // Uniform in [0, 1).
  float uniformFloat() { return float(nextU32() >> 8) * 0x1p-24f; }
  double uniformDouble() {
    uint64_t v = (uint64_t(nextU32()) << 21) ^ (nextU32() >> 11);
    return double(v & ((1ULL << 53) - 1)) * 0x1p-53;
  }
  // Uniform integer in [0, n).
  uint32_t uniformInt(uint32_t n) { return uint32_t((uint64_t(nextU32()) * n) >> 32); }

 private:
  uint64_t state_ = 0, inc_ = 1;
};

}  // namespace dome
