#include "dome/eval/error_coloring.h"

#include "dome/eval/color_map.h"

#include <stdexcept>

namespace dome::eval {

std::vector<double> vertexDistances(const TriangleMesh& mesh, const PointMeshDistance& target) {
  std::vector<double> distances(mesh.positions.size());
#pragma omp parallel for schedule(dynamic, 1024)
  for (long long i = 0; i < (long long)mesh.positions.size(); ++i)
    distances[size_t(i)] = target.closest(mesh.positions[size_t(i)].cast<double>()).distance;
  return distances;
}

TriangleMesh colorMeshByValue(const TriangleMesh& mesh, const std::vector<double>& values, double maxValue,
                              const std::vector<uint8_t>& valid) {
  if (values.size() != mesh.positions.size()) throw std::invalid_argument("colorMeshByValue: one value per vertex");
  TriangleMesh out = mesh;
  out.colors.resize(mesh.positions.size());
  const double scale = maxValue > 0 ? 1.0 / maxValue : 0.0;
  for (size_t i = 0; i < values.size(); ++i)
    out.colors[i] = (!valid.empty() && !valid[i]) ? Eigen::Vector3f::Constant(0.5f) : viridis(values[i] * scale);
  return out;
}

}  // namespace dome::eval
