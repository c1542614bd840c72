// CPU features checked at run time where GCC's and clang's
// __builtin_cpu_supports differ: clang 14 (the fuzz build's compiler)
// refuses "f16c" at compile time, so that one is read from CPUID.
#pragma once
#include <cpuid.h>

namespace dome {

// F16C (half <-> float conversion of 4 or 8 lanes); its 8-lane forms need
// AVX, whose check also covers the OS saving the YMM registers.
inline bool cpuHasF16c() {
  unsigned a = 0, b = 0, c = 0, d = 0;
  if (!__get_cpuid(1, &a, &b, &c, &d)) return false;
  return (c & bit_F16C) != 0 && __builtin_cpu_supports("avx");
}

}  // namespace dome
