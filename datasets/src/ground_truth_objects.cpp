#include "dome/datasets/ground_truth_objects.h"

#include "dome/datasets/error.h"
#include "dome/datasets/shapes.h"

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>
#include <cmath>
#include <map>

namespace dome {

Eigen::Vector3d echiniteCentre(const EchiniteParams& p) { return {0, 0, p.height * p.baseFlatness}; }

double echiniteRadiusAlong(const EchiniteParams& p, const Eigen::Vector3d& dIn) {
  Eigen::Vector3d d = dIn.normalized();
  double theta = std::acos(std::clamp(d.z(), -1.0, 1.0));  // from +z
  double phi = std::atan2(d.y(), d.x());
  // Outline: rounded pentagon in azimuth; profile: an ellipsoid of semi-axes
  // (R, R, H - base) above the equator and (R, R, base) below it.
  double outline = p.radius * (1.0 - p.pentagonality * 0.5 * (1.0 - std::cos(5.0 * phi)));
  double above = p.height * (1.0 - p.baseFlatness), below = p.height * p.baseFlatness;
  // Below the equator a deeper ellipsoid is cut by the plane of the sole, so
  // the fossil rests on the holder on a flat sole.
  double vertical = d.z() >= 0 ? above : 1.6 * below;
  double s = std::sin(theta), c = std::cos(theta);
  double r = 1.0 / std::sqrt(s * s / (outline * outline) + c * c / (vertical * vertical));
  if (d.z() < 0) r = std::min(r, below / std::max(1e-9, -c));

  auto angularDistance = [&](double theta0, double phi0) {
    Eigen::Vector3d c0(std::sin(theta0) * std::cos(phi0), std::sin(theta0) * std::sin(phi0), std::cos(theta0));
    return std::acos(std::clamp(c0.dot(d), -1.0, 1.0));
  };
  // Tubercles: rows of bumps along five ambulacra running from the apex to the ambitus.
  double bumps = 0;
  double tubercleAngle = p.tubercleRadius / p.radius;
  for (int a = 0; a < 5; ++a) {
    double phiA = 2 * M_PI * a / 5;  // the lobes of the outline are at these azimuths
    for (int row = 0; row < p.tubercleRows; ++row) {
      double offset = (row - (p.tubercleRows - 1) / 2.0) * 2.4 * tubercleAngle;
      for (double t0 = 0.18; t0 < 1.75; t0 += 2.2 * tubercleAngle) {
        double phi0 = phiA + offset / std::max(0.2, std::sin(t0));
        double dist = angularDistance(t0, phi0);
        if (dist < 3 * tubercleAngle) bumps += std::exp(-0.5 * std::pow(dist / (0.5 * tubercleAngle), 2));
      }
    }
  }
  r += p.tubercleHeight * std::min(bumps, 1.2);
  // The defect: a smooth dent (cosine cap) between two ambulacra on the side.
  double defectAngle = p.defectRadius / p.radius;
  double dist = angularDistance(p.defectPolarDeg * M_PI / 180, p.defectAzimuthDeg * M_PI / 180);
  if (dist < defectAngle) r -= p.defectDepth * 0.5 * (1 + std::cos(M_PI * dist / defectAngle));
  return r;
}

TriangleMesh makeEchinite(const EchiniteParams& p) {
  // A latitude-longitude grid around the centre with a vertex at each pole.
  const int nLat = p.latitudeSegments, nLon = p.longitudeSegments;
  Eigen::Vector3d centre = echiniteCentre(p);
  TriangleMesh mesh;
  auto add = [&](double theta, double phi) {
    Eigen::Vector3d d(std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi), std::cos(theta));
    mesh.positions.push_back((centre + echiniteRadiusAlong(p, d) * d).cast<float>());
  };
  add(0, 0);
  for (int i = 1; i < nLat; ++i)
    for (int j = 0; j < nLon; ++j) add(M_PI * i / nLat, 2 * M_PI * j / nLon);
  add(M_PI, 0);
  const int bottom = int(mesh.positions.size()) - 1;
  auto ring = [&](int i, int j) { return 1 + (i - 1) * nLon + (j % nLon); };
  for (int j = 0; j < nLon; ++j) mesh.triangles.push_back({0, ring(1, j), ring(1, j + 1)});
  for (int i = 1; i < nLat - 1; ++i)
    for (int j = 0; j < nLon; ++j) {
      mesh.triangles.push_back({ring(i, j), ring(i + 1, j), ring(i + 1, j + 1)});
      mesh.triangles.push_back({ring(i, j), ring(i + 1, j + 1), ring(i, j + 1)});
    }
  for (int j = 0; j < nLon; ++j) mesh.triangles.push_back({bottom, ring(nLat - 1, j + 1), ring(nLat - 1, j)});
  // Rest exactly on the holder.
  float lowest = boundingBox(mesh).min().z();
  for (auto& v : mesh.positions) v.z() -= lowest;
  mesh.normals = computeVertexNormals(mesh);
  return mesh;
}

TriangleMesh makePlanarSample(double size, double thickness, int segments) {
  // Top and bottom are grids of `segments` squares a side; the four sides are
  // strips of rows about as tall as a square is wide, so every edge is short
  // (displacement moves only the top, but subdivision treats all alike).
  TriangleMesh mesh;
  const double h = size / 2, step = size / segments;
  const int rows = std::max(1, int(std::ceil(thickness / step)));
  auto grid = [&](double z) {
    int base = int(mesh.positions.size());
    for (int i = 0; i <= segments; ++i)
      for (int j = 0; j <= segments; ++j)
        mesh.positions.emplace_back(float(-h + step * j), float(-h + step * i), float(z));
    return base;
  };
  const int top = grid(thickness), bottom = grid(0.0);
  auto at = [&](int base, int i, int j) { return base + i * (segments + 1) + j; };
  for (int i = 0; i < segments; ++i)
    for (int j = 0; j < segments; ++j) {
      mesh.triangles.push_back({at(top, i, j), at(top, i, j + 1), at(top, i + 1, j + 1)});
      mesh.triangles.push_back({at(top, i, j), at(top, i + 1, j + 1), at(top, i + 1, j)});
      mesh.triangles.push_back({at(bottom, i, j), at(bottom, i + 1, j + 1), at(bottom, i, j + 1)});
      mesh.triangles.push_back({at(bottom, i, j), at(bottom, i + 1, j), at(bottom, i + 1, j + 1)});
    }
  // The rim, counter-clockwise seen from above, as (i, j) grid positions.
  std::vector<std::pair<int, int>> rim;
  for (int j = 0; j < segments; ++j) rim.push_back({0, j});
  for (int i = 0; i < segments; ++i) rim.push_back({i, segments});
  for (int j = segments; j > 0; --j) rim.push_back({segments, j});
  for (int i = segments; i > 0; --i) rim.push_back({i, 0});
  const int n = int(rim.size());
  // Row r of the sides (0 = top rim, rows = bottom rim); inner rows get new vertices.
  std::vector<std::vector<int>> ring(size_t(rows + 1), std::vector<int>(size_t(n)));
  for (int k = 0; k < n; ++k) {
    ring[0][size_t(k)] = at(top, rim[size_t(k)].first, rim[size_t(k)].second);
    ring[size_t(rows)][size_t(k)] = at(bottom, rim[size_t(k)].first, rim[size_t(k)].second);
    for (int r = 1; r < rows; ++r) {
      Eigen::Vector3f p = mesh.positions[size_t(ring[0][size_t(k)])];
      p.z() = float(thickness * (1.0 - double(r) / rows));
      ring[size_t(r)][size_t(k)] = int(mesh.positions.size());
      mesh.positions.push_back(p);
    }
  }
  for (int r = 0; r < rows; ++r)
    for (int k = 0; k < n; ++k) {
      int a = ring[size_t(r)][size_t(k)], b = ring[size_t(r)][size_t((k + 1) % n)];
      int a0 = ring[size_t(r + 1)][size_t(k)], b0 = ring[size_t(r + 1)][size_t((k + 1) % n)];
      mesh.triangles.push_back({a, a0, b0});
      mesh.triangles.push_back({a, b0, b});
    }
  mesh.normals = computeVertexNormals(mesh);
  // The top's normals point straight up (the rim's averaged normals would tilt the sample's edge).
  for (int i = 0; i <= segments; ++i)
    for (int j = 0; j <= segments; ++j) mesh.normals[size_t(at(top, i, j))] = Eigen::Vector3f::UnitZ();
  return mesh;
}

TriangleMesh placeInWorkingVolume(const TriangleMesh& mesh, double size, double floatHeight) {
  Eigen::AlignedBox3f box = boundingBox(mesh);
  Eigen::Vector3f extent = box.sizes();
  float scale = float(size / std::max(1e-12f, extent.maxCoeff()));
  Eigen::Vector3f centre = box.center();
  TriangleMesh out = mesh;
  for (auto& v : out.positions) {
    v = (v - Eigen::Vector3f(centre.x(), centre.y(), box.min().z())) * scale;
    v.z() += float(floatHeight);
  }
  return out;
}

TriangleMesh subdivideToEdgeLength(const TriangleMesh& mesh, double maxEdge, size_t maxTriangles) {
  // Split every edge longer than maxEdge at its midpoint (shared between the
  // two faces of the edge, so closed stays closed), re-triangulate each face
  // by how many of its edges were split, and repeat until none is too long.
  // Only long edges are split, so coarse flat parts stay coarse.
  TriangleMesh current = mesh;
  if (current.normals.size() != current.positions.size()) current.normals = computeVertexNormals(current);
  const bool uvs = current.uvs.size() == current.positions.size();
  const float limit = float(maxEdge);
  for (;;) {
    std::map<std::pair<int, int>, int> midpoints;
    auto length = [&](int a, int b) { return (current.positions[size_t(a)] - current.positions[size_t(b)]).norm(); };
    auto midpoint = [&](int a, int b) -> int {
      if (length(a, b) <= limit) return -1;
      auto key = std::make_pair(std::min(a, b), std::max(a, b));
      auto [it, inserted] = midpoints.emplace(key, int(current.positions.size()));
      if (inserted) {
        current.positions.push_back(0.5f * (current.positions[size_t(a)] + current.positions[size_t(b)]));
        Eigen::Vector3f n = current.normals[size_t(a)] + current.normals[size_t(b)];
        current.normals.push_back(n.norm() > 0 ? Eigen::Vector3f(n.normalized()) : current.normals[size_t(a)]);
        if (uvs) current.uvs.push_back(0.5f * (current.uvs[size_t(a)] + current.uvs[size_t(b)]));
      }
      return it->second;
    };
    std::vector<Eigen::Vector3i> next;
    next.reserve(current.triangles.size() * 2);
    for (const auto& t : current.triangles) {
      int m[3] = {midpoint(t[0], t[1]), midpoint(t[1], t[2]), midpoint(t[2], t[0])};
      int splits = (m[0] >= 0) + (m[1] >= 0) + (m[2] >= 0);
      if (splits == 0) {
        next.push_back(t);
      } else if (splits == 3) {
        next.insert(next.end(), {{t[0], m[0], m[2]}, {t[1], m[1], m[0]}, {t[2], m[2], m[1]}, {m[0], m[1], m[2]}});
      } else {
        // Rotate so the first split edge is (a, b): edge k of t runs from t[k] to t[k+1].
        int k = m[0] >= 0 ? 0 : (m[1] >= 0 ? 1 : 2);
        if (splits == 2 && m[(k + 2) % 3] >= 0) k = (k + 2) % 3;  // two splits: (a,b) and (b,c)
        int a = t[k], b = t[(k + 1) % 3], c = t[(k + 2) % 3];
        int mab = m[k], mbc = m[(k + 1) % 3];
        if (splits == 1) {
          next.insert(next.end(), {{a, mab, c}, {mab, b, c}});
        } else {
          next.push_back({mab, b, mbc});
          // The quad (a, mab, mbc, c) is cut along its shorter diagonal.
          if (length(a, mbc) <= length(mab, c))
            next.insert(next.end(), {{a, mab, mbc}, {a, mbc, c}});
          else
            next.insert(next.end(), {{a, mab, c}, {mab, mbc, c}});
        }
      }
    }
    if (midpoints.empty()) return current;
    if (next.size() > maxTriangles)
      throw InputError("subdividing to edges of " + std::to_string(maxEdge * 1000) + " mm would exceed " +
                       std::to_string(maxTriangles) + " triangles");
    current.triangles = std::move(next);
  }
}

TriangleMesh displaceMesh(const TriangleMesh& base, const MesoMaterial& material) {
  TriangleMesh out = base;
  std::vector<Eigen::Vector3f> normals =
      base.normals.size() == base.positions.size() ? base.normals : computeVertexNormals(base);
  #pragma omp parallel for schedule(static)
  for (long i = 0; i < long(out.positions.size()); ++i) {
    Eigen::Vector3d p = base.positions[size_t(i)].cast<double>();
    out.positions[size_t(i)] += float(material.height(p)) * normals[size_t(i)];
  }
  out.normals = computeVertexNormals(out);
  return out;
}

void assignSurfaceUvs(TriangleMesh& mesh, const TriangleMesh& base, const MesoMaterial& material) {
  if (base.positions.size() != mesh.positions.size())
    throw std::invalid_argument("assignSurfaceUvs: the base mesh must share the mesh's vertices");
  mesh.uvs.resize(mesh.positions.size());
  for (size_t i = 0; i < mesh.positions.size(); ++i)
    mesh.uvs[i] = material.surfaceUv(base.positions[i].cast<double>()).cast<float>();
}

TriangleMesh makeGroundTruthObject(const ObjectSpec& spec, double maxEdge) {
  TriangleMesh m = makeGroundTruthShape(spec, maxEdge);
  return maxEdge > 0 ? subdivideToEdgeLength(m, maxEdge) : m;
}

TriangleMesh makeGroundTruthShape(const ObjectSpec& spec, double maxEdge) {
  // Segments along a length L so that edges are about maxEdge (or the defaults).
  auto segments = [&](double length, int fallback) {
    return maxEdge > 0 ? std::max(fallback, int(std::ceil(length / maxEdge))) : fallback;
  };
  if (spec.shape == "echinite") {
    EchiniteParams params = spec.echinite;
    // The meridian is about pi R long; the latitude steps stretch by up to ~1.5 near the sole's rim.
    params.latitudeSegments = segments(1.6 * M_PI * params.radius, params.latitudeSegments);
    params.longitudeSegments = std::max(params.longitudeSegments, segments(2 * M_PI * params.radius, 0));
    TriangleMesh m = makeEchinite(params);
    for (auto& v : m.positions) v.z() += float(spec.floatHeight);
    return m;
  }
  if (spec.shape == "sphere") {
    int level = 5;  // 20 * 4^5 faces; icosphere edges are about 1.1 r / 2^level
    while (maxEdge > 0 && 1.1 * spec.size / 2 / std::pow(2.0, level) > maxEdge && level < 9) ++level;
    return makeIcosphere(spec.size / 2, level, {0, 0, spec.size / 2 + spec.floatHeight});
  }
  if (spec.shape == "torus") {
    // Standing upright so the hole is seen edge-on from the dome's lower rings.
    TriangleMesh m = makeTorus(spec.size * 0.35, spec.size * 0.15, segments(2 * M_PI * spec.size * 0.5, 96),
                               segments(2 * M_PI * spec.size * 0.15, 48));
    for (auto& v : m.positions) v = Eigen::Vector3f(v.x(), v.z(), v.y());
    for (auto& n : m.normals) n = Eigen::Vector3f(n.x(), n.z(), n.y());
    for (auto& t : m.triangles) std::swap(t[1], t[2]);  // the swap of y and z mirrors: restore orientation
    return placeInWorkingVolume(m, spec.size, spec.floatHeight);
  }
  if (spec.shape == "sample") {
    TriangleMesh m = makePlanarSample(spec.size, 0.004, segments(spec.size, 64));
    for (auto& v : m.positions) v.z() += float(spec.floatHeight);
    return m;
  }
  // Anything else is a mesh file.
  TriangleMesh m = placeInWorkingVolume(readMesh(spec.shape), spec.size, spec.floatHeight);
  m.normals = computeVertexNormals(m);
  return m;
}

nlohmann::json jsonFromObjectSpec(const ObjectSpec& spec) {
  const EchiniteParams& e = spec.echinite;
  return {{"shape", spec.shape},
          {"size", spec.size},
          {"float_height", spec.floatHeight},
          {"echinite",
           {{"radius", e.radius}, {"height", e.height}, {"pentagonality", e.pentagonality},
            {"base_flatness", e.baseFlatness}, {"tubercle_rows", e.tubercleRows},
            {"tubercle_height", e.tubercleHeight}, {"tubercle_radius", e.tubercleRadius},
            {"defect_depth", e.defectDepth}, {"defect_radius", e.defectRadius},
            {"defect_azimuth_deg", e.defectAzimuthDeg}, {"defect_polar_deg", e.defectPolarDeg},
            {"latitude_segments", e.latitudeSegments}, {"longitude_segments", e.longitudeSegments}}}};
}

}  // namespace dome
