// Internal: keys for a triangle mesh's undirected edges (hash maps of edge uses).
#pragma once
#include <cstdint>
#include <utility>

namespace dome::btf {

inline uint64_t undirectedEdgeKey(int a, int b) {
  if (a > b) std::swap(a, b);
  return (uint64_t(uint32_t(a)) << 32) | uint32_t(b);
}

}  // namespace dome::btf
