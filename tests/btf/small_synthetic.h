// Shared by the BTF test files: a small synthetic BTF over the first rings
// of the Bonn layout.
#pragma once
#include "dome/btf/synthetic.h"

#include <cstdint>

namespace dome::test {

inline btf::Btf smallSyntheticBtf(int size, int rings, uint64_t seed) {
  btf::SyntheticBtfSpec spec;
  spec.width = spec.height = size;
  spec.lights = spec.views = btf::bonnLayout(rings);
  spec.seed = seed;
  return btf::syntheticBtf(spec);
}

}  // namespace dome::test
