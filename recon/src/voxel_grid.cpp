#include "dome/recon/voxel_grid.h"

#include "dome/datasets/atomic_file.h"
#include "dome/datasets/error.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <new>

namespace dome::recon {

void* allocateLarge(size_t bytes) {
  const size_t rounded = (std::max<size_t>(bytes, 1) + 63) / 64 * 64;
  void* block = std::aligned_alloc(64, rounded);
  if (!block) throw std::bad_alloc();
  return block;
}

VoxelGrid gridForBox(const Eigen::AlignedBox3d& box, int resolution) {
  if (resolution < 1) throw InputError("grid resolution must be at least 1");
  Eigen::Vector3d extent = box.max() - box.min();
  if (!(extent.minCoeff() > 0) || !extent.allFinite()) throw InputError("grid box is empty or not finite");
  VoxelGrid grid;
  grid.voxelSize = extent.maxCoeff() / resolution;
  grid.origin = box.min();
  for (int a = 0; a < 3; ++a)
    grid.dims[a] = std::max(1, int(std::ceil(extent[a] / grid.voxelSize - 1e-9)));
  return grid;
}

size_t Occupancy::insideCount() const {
  size_t n = 0;
  for (uint8_t v : inside) n += v != 0;
  return n;
}

void writeOccupancy(const std::filesystem::path& path, const Occupancy& occ) {
  const VoxelGrid& g = occ.grid;
  nlohmann::json header = {{"dims", {g.dims.x(), g.dims.y(), g.dims.z()}},
                           {"origin", {g.origin.x(), g.origin.y(), g.origin.z()}},
                           {"voxelSize", g.voxelSize}};
  std::string data = "dome-occupancy 1\n" + header.dump() + "\n";
  size_t start = data.size();
  data.resize(start + (occ.inside.size() + 7) / 8, '\0');
  for (size_t n = 0; n < occ.inside.size(); ++n)
    if (occ.inside[n]) data[start + n / 8] = char(uint8_t(data[start + n / 8]) | (1u << (n % 8)));
  writeFileAtomically(path, data);
}

Occupancy readOccupancy(const std::filesystem::path& path) {
  std::string data = readFile(path);
  const std::string magic = "dome-occupancy 1\n";
  if (data.compare(0, magic.size(), magic) != 0) throw InputError(path.string() + ": not a dome occupancy file");
  size_t eol = data.find('\n', magic.size());
  if (eol == std::string::npos) throw InputError(path.string() + ": truncated header");
  Occupancy occ;
  try {
    nlohmann::json h = nlohmann::json::parse(data.substr(magic.size(), eol - magic.size()));
    for (int a = 0; a < 3; ++a) {
      occ.grid.dims[a] = h.at("dims").at(a).get<int>();
      occ.grid.origin[a] = h.at("origin").at(a).get<double>();
    }
    occ.grid.voxelSize = h.at("voxelSize").get<double>();
  } catch (const nlohmann::json::exception& e) {
    throw InputError(path.string() + ": bad header: " + e.what());
  }
  if (occ.grid.dims.minCoeff() < 1 || !(occ.grid.voxelSize > 0)) throw InputError(path.string() + ": bad grid");
  size_t count = occ.grid.count(), start = eol + 1;
  if (data.size() != start + (count + 7) / 8) throw InputError(path.string() + ": size does not match the grid");
  occ.inside.resize(count);
  for (size_t n = 0; n < count; ++n) occ.inside[n] = (uint8_t(data[start + n / 8]) >> (n % 8)) & 1;
  return occ;
}

}  // namespace dome::recon
