// IEEE 754 binary16 storage for BTF values (Imath's conversions: exact
// half -> float by table, round-to-nearest-even float -> half).
#pragma once
#include <Imath/half.h>

#include <cstdint>

namespace dome::btf {

inline float halfToFloat(uint16_t bits) { return imath_half_to_float(bits); }
inline uint16_t floatToHalf(float value) { return imath_float_to_half(value); }
// The float nearest to `value` that half can store.
inline float roundToHalf(float value) { return halfToFloat(floatToHalf(value)); }

}  // namespace dome::btf
