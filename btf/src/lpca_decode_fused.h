// The LPCA decode in one pass, for CPUs with AVX2, FMA and F16C (internal
// to the library). It computes what LpcaEvaluator::evaluate computes for
// half blocks of 32 values (C <= 8) with interpolated directions and the
// exact or dominant texel filter: the light and view lookups of
// HemisphereTriangulation::lookup, the 4 bilinear texels grouped by cluster
// and the block blend of lpca_decode.h. The difference is where the work
// runs: the cone coordinates, the grouping and the block offsets are
// computed in vector registers, in one function, with no job handed
// between steps: a third fewer instructions per lookup (callgrind: 746
// against 1144 on the benchmark's 27 x 27 model, 865 against 1266 on the
// 151 x 151 one), and the time of a lookup whose blocks are in L2 follows
// the instruction count (the CPU overlaps consecutive lookups further).
// Rare cases (a direction outside its cell's first face, a degenerate
// direction) take HemisphereTriangulation::lookup itself.
#pragma once
#include "dome/btf/lpca_evaluator.h"  // FusedModel

#include <cstddef>
#include <cstdint>

namespace dome::btf::detail {

#if defined(__x86_64__) && defined(__GNUC__)
#define DOME_BTF_FUSED_TARGET __attribute__((target("avx2,fma,f16c")))
#else
#define DOME_BTF_FUSED_TARGET
#endif

// Whether this CPU runs fusedDecode (AVX2, FMA and F16C).
bool fusedDecodeSupported();

// The decoded value at uv (clamped to [0, 1]^2) for the light and view
// directions (local frame), as LpcaEvaluator::evaluate with
// TexelFilter::Exact (dominant false) or ::Dominant (true) and
// DirectionFilter::Interpolate.
DOME_BTF_FUSED_TARGET void fusedDecode(const FusedModel& model, const HemisphereTriangulation& lights,
                                       const HemisphereTriangulation& views, const float uv[2], const float light[3],
                                       const float view[3], bool dominant, float out[3]);

// fusedDecode for two light directions (light: 2 x 3 values, out: 2 x 3)
// at one uv and view, each value bit-identical to fusedDecode's: the two
// decodes share their view lookup, texels and coefficients, and overlap
// their block reads.
DOME_BTF_FUSED_TARGET void fusedDecodePair(const FusedModel& model, const HemisphereTriangulation& lights,
                                           const HemisphereTriangulation& views, const float uv[2],
                                           const float light[6], const float view[3], bool dominant, float out[6]);

}  // namespace dome::btf::detail
