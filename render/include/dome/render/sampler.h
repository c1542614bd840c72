// Per-pixel-sample random numbers that depend only on (seed, pixel, sample
// index, dimension), never on threads. The default is Owen-scrambled Sobol:
// each 2D dimension pair takes the first two Sobol dimensions (a (0,2)-sequence,
// stratified at every power of two), scrambled and index-shuffled per pixel and
// pair with hash-based nested uniform scrambling ("padding", Burley 2020,
// "Practical Hash-based Owen Scrambling"). The independent sampler is plain PCG32.
#pragma once
#include "dome/datasets/random.h"
#include "dome/render/frame.h"

#include <cstdint>

namespace dome::render {

class Sampler {
 public:
  virtual ~Sampler() = default;
  virtual float get1D() = 0;
  virtual Vec2 get2D() = 0;
};

class IndependentSampler final : public Sampler {
 public:
  IndependentSampler(uint64_t seed, uint64_t pixel, uint64_t sampleIndex) : rng_(hashSeed(seed, pixel, sampleIndex)) {}
  explicit IndependentSampler(const Rng& rng) : rng_(rng) {}
  float get1D() override { return rng_.uniformFloat(); }
  Vec2 get2D() override {
    float x = rng_.uniformFloat();
    return {x, rng_.uniformFloat()};
  }

 private:
  Rng rng_;
};

class SobolSampler final : public Sampler {
 public:
  SobolSampler(uint64_t seed, uint64_t pixel, uint32_t sampleIndex)
      : key_(hashSeed(seed, pixel, 0x50b01)), index_(sampleIndex) {}
  float get1D() override;
  Vec2 get2D() override;

 private:
  uint64_t key_;
  uint32_t index_;
  uint32_t dimension_ = 0;
};

// Building blocks, public for tests.
uint32_t reverseBits32(uint32_t v);
uint32_t nestedUniformScramble(uint32_t v, uint32_t seed);  // Owen scrambling of a 0.32 fixed-point value
uint32_t sobolDimension0(uint32_t index);                   // van der Corput, 0.32 fixed point
uint32_t sobolDimension1(uint32_t index);

}  // namespace dome::render
