// A regular grid of cubic voxels over an axis-aligned box, and its occupancy.
#pragma once
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <utility>
#include <vector>

namespace dome::recon {

struct VoxelGrid {
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();  // low corner of voxel (0, 0, 0)
  double voxelSize = 1.0;
  Eigen::Vector3i dims = Eigen::Vector3i::Zero();

  size_t count() const { return size_t(dims.x()) * dims.y() * dims.z(); }
  size_t index(int i, int j, int k) const { return (size_t(k) * dims.y() + j) * dims.x() + i; }
  // Voxel centre; every carver evaluates exactly this expression (per axis).
  Eigen::Vector3d center(int i, int j, int k) const {
    return {origin.x() + (i + 0.5) * voxelSize, origin.y() + (j + 0.5) * voxelSize, origin.z() + (k + 0.5) * voxelSize};
  }
  Eigen::AlignedBox3d box() const { return {origin, origin + dims.cast<double>() * voxelSize}; }
};

// Cubic voxels covering `box`, `resolution` of them along its longest side
// (the other sides are rounded up, so the grid covers the whole box).
VoxelGrid gridForBox(const Eigen::AlignedBox3d& box, int resolution);

// A 64-byte aligned block freed by std::free (the silhouette pyramids).
// Large arrays here are not advised as transparent huge pages (sessions 3-5
// did): with THP's defrag set to `madvise` (Debian's default) a huge-page
// fault may stall on compaction for tens of ms once memory is fragmented,
// and the fewer TLB misses did not show (session 6, same machine, same code
// otherwise: 512^3 carving 0.23-0.27 s with the advice, 0.20 s without;
// 256^3 0.071-0.072 s either way; refined marching cubes 0.22-0.31 s
// against 0.12-0.13 s).
void* allocateLarge(size_t bytes);

// An allocator whose resize() leaves new elements uninitialised: the
// carvers write every voxel themselves, in parallel, so zeroing the grid
// first would be a serial pass over it (and its page faults on one thread).
template <typename T>
struct UninitializedAllocator : std::allocator<T> {
  template <typename U>
  struct rebind {
    using other = UninitializedAllocator<U>;
  };
  UninitializedAllocator() = default;
  template <typename U>
  UninitializedAllocator(const UninitializedAllocator<U>&) noexcept {}
  template <typename U>
  void construct(U* p) noexcept {
    ::new (static_cast<void*>(p)) U;
  }
  template <typename U, typename... Args>
  void construct(U* p, Args&&... args) {
    ::new (static_cast<void*>(p)) U(std::forward<Args>(args)...);
  }
};
template <typename T, typename U>
bool operator==(const UninitializedAllocator<T>&, const UninitializedAllocator<U>&) noexcept {
  return true;
}
template <typename T, typename U>
bool operator!=(const UninitializedAllocator<T>&, const UninitializedAllocator<U>&) noexcept {
  return false;
}

struct Occupancy {
  VoxelGrid grid;
  // 1 inside the hull, indexed by grid.index; resize() does not zero it.
  std::vector<uint8_t, UninitializedAllocator<uint8_t>> inside;
  size_t insideCount() const;
  bool at(int i, int j, int k) const { return inside[grid.index(i, j, k)] != 0; }
};

// Occupancy files: the line "dome-occupancy 1", one line of JSON (dims,
// origin, voxelSize), then one bit per voxel in grid.index order (bit n % 8
// of byte n / 8). Written atomically; reading names the file on errors.
void writeOccupancy(const std::filesystem::path& path, const Occupancy& occupancy);
Occupancy readOccupancy(const std::filesystem::path& path);

}  // namespace dome::recon
