// Benchmarks of the geometric metrics on the glmark2 bunny (69,666 triangles):
//   PointQuery/{Embree,BruteForce}: the same closest-point queries (points
//     near the surface) through the Embree BVH and by scanning every triangle;
//   GeometricErrorBunny: the whole `dome-eval geom` computation of a
//     decimated, perturbed copy against the bunny;
//   VolumeIouLens: the voxel IoU's error against a closed form, by resolution;
//   ReadMesh/{readMesh,assimpJoin}: reading the demo's ground-truth surface
//     (echinite with leather, 532k vertices) through readMesh, and through
//     assimp with its JoinIdenticalVertices alone (readMesh's first step
//     before session 8, which also joined again through a string map).
// --write-bunny-copy=PATH writes that copy as PLY (to time the CLI on it) and exits.
#include "dome/datasets/mesh.h"
#include "dome/datasets/random.h"
#include "dome/eval/geometric_error.h"
#include "dome/eval/point_mesh_distance.h"
#include "dome/eval/surface_sampling.h"
#include "dome/eval/volume_iou.h"
#include "dome/datasets/shapes.h"
#include "dome/eval/synthetic_capture.h"

#include <assimp/Importer.hpp>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <benchmark/benchmark.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <map>
#include <string>
#include <tuple>

namespace {

using namespace dome;
using namespace dome::eval;

const TriangleMesh& bunny() {
  static const TriangleMesh mesh = readMesh(DOME_TEST_BUNNY);
  return mesh;
}

// Vertex clustering on a grid of `cells` along the diagonal (a crude
// decimation), then every vertex moved along its normal by Gaussian noise of
// `sigma` times the diagonal.
TriangleMesh decimatedPerturbedCopy(const TriangleMesh& mesh, double cells, double sigma) {
  const Eigen::AlignedBox3f box = boundingBox(mesh);
  const double diagonal = box.diagonal().norm(), h = diagonal / cells;
  std::map<std::tuple<int, int, int>, int> clusterOf;
  std::vector<Eigen::Vector3d> sums;
  std::vector<int> counts, remap(mesh.positions.size());
  for (size_t i = 0; i < mesh.positions.size(); ++i) {
    Eigen::Vector3f q = (mesh.positions[i] - box.min()) / float(h);
    auto key = std::make_tuple(int(q.x()), int(q.y()), int(q.z()));
    auto [it, inserted] = clusterOf.emplace(key, int(sums.size()));
    if (inserted) sums.emplace_back(Eigen::Vector3d::Zero()), counts.push_back(0);
    sums[size_t(it->second)] += mesh.positions[i].cast<double>();
    ++counts[size_t(it->second)];
    remap[i] = it->second;
  }
  TriangleMesh out;
  for (size_t c = 0; c < sums.size(); ++c) out.positions.push_back((sums[c] / counts[c]).cast<float>());
  for (const Eigen::Vector3i& t : mesh.triangles) {
    Eigen::Vector3i r(remap[size_t(t[0])], remap[size_t(t[1])], remap[size_t(t[2])]);
    if (r[0] != r[1] && r[1] != r[2] && r[0] != r[2]) out.triangles.push_back(r);
  }
  std::vector<Eigen::Vector3f> normals = computeVertexNormals(out);
  for (size_t i = 0; i < out.positions.size(); ++i) {
    Rng rng(hashSeed(99, i));
    // Box-Muller.
    const double u1 = std::max(rng.uniformDouble(), 1e-300), u2 = rng.uniformDouble();
    const double g = std::sqrt(-2 * std::log(u1)) * std::cos(2 * M_PI * u2);
    out.positions[i] += normals[i].normalized() * float(g * sigma * diagonal);
  }
  return out;
}

std::vector<Eigen::Vector3d> queryPoints(const TriangleMesh& mesh, size_t count) {
  SurfaceSamples s = sampleSurface(mesh, count, 5);
  const double diagonal = boundingBox(mesh).diagonal().norm();
  std::vector<Eigen::Vector3d> points;
  for (size_t i = 0; i < count; ++i) {
    Rng rng(hashSeed(6, i));
    points.push_back(s.positions[i] + s.normals[i] * (rng.uniformDouble() - 0.5) * 0.05 * diagonal);
  }
  return points;
}

void BM_PointQueryEmbree(benchmark::State& state) {
  static const PointMeshDistance bvh(bunny());
  const std::vector<Eigen::Vector3d> points = queryPoints(bunny(), 256);
  for (auto _ : state)
    for (const auto& p : points) benchmark::DoNotOptimize(bvh.closest(p).distance);
  state.SetItemsProcessed(int64_t(state.iterations()) * int64_t(points.size()));
}
BENCHMARK(BM_PointQueryEmbree)->Unit(benchmark::kMillisecond);

void BM_PointQueryBruteForce(benchmark::State& state) {
  const std::vector<Eigen::Vector3d> points = queryPoints(bunny(), 256);
  for (auto _ : state)
    for (const auto& p : points) benchmark::DoNotOptimize(closestPointBruteForce(bunny(), p).distance);
  state.SetItemsProcessed(int64_t(state.iterations()) * int64_t(points.size()));
}
BENCHMARK(BM_PointQueryBruteForce)->Unit(benchmark::kMillisecond);

void BM_PointQueryBuildEmbree(benchmark::State& state) {
  for (auto _ : state) {
    PointMeshDistance bvh(bunny());
    benchmark::DoNotOptimize(&bvh);
  }
}
BENCHMARK(BM_PointQueryBuildEmbree)->Unit(benchmark::kMillisecond);

// Arguments: samples per mesh, IoU resolution (0: no IoU).
void BM_GeometricErrorBunny(benchmark::State& state) {
  static const TriangleMesh copy = decimatedPerturbedCopy(bunny(), 60, 0.002);
  GeometricErrorOptions options;
  options.reconstructionSamples = options.groundTruthSamples = size_t(state.range(0));
  options.iouResolution = int(state.range(1));
  GeometricError e;
  for (auto _ : state) e = computeGeometricError(copy, bunny(), options);
  state.counters["chamfer_l1"] = e.chamferL1;
  state.counters["f_score"] = e.fScore;
  state.counters["iou"] = e.volume ? e.volume->iou : 0.0;
  state.counters["copy_triangles"] = double(copy.triangleCount());
}
BENCHMARK(BM_GeometricErrorBunny)->Args({100000, 0})->Args({100000, 128})->Args({1000000, 0})
    ->Unit(benchmark::kMillisecond)->UseRealTime();

// Voxel IoU against the analytic lens of two unit balls 1 apart, by
// resolution: the error the IoU figure carries (icospheres of 81,920 faces
// lose 0.01% of the ball's volume).
void BM_VolumeIouLens(benchmark::State& state) {
  static const TriangleMesh a = makeIcosphere(1.0, 6), b = makeIcosphere(1.0, 6, {1.0, 0, 0});
  const double lens = M_PI * 5.0 / 12.0, ball = 4.0 / 3.0 * M_PI;
  const double exact = lens / (2 * ball - lens);
  VolumeIou v;
  for (auto _ : state) v = computeVolumeIou(a, b, int(state.range(0)));
  state.counters["iou"] = v.iou;
  state.counters["iou_rel_error"] = (v.iou - exact) / exact;
  state.counters["volume_rel_error"] = (v.volumeA - ball) / ball;
}
BENCHMARK(BM_VolumeIouLens)->Arg(32)->Arg(64)->Arg(128)->Arg(256)->Unit(benchmark::kMillisecond)->UseRealTime();

std::filesystem::path surfacePlyPath() {
  return std::filesystem::temp_directory_path() / "dome_bench_echinite_surface.ply";
}

// The demo's ground-truth surface, written once as dome's PLY (removed at exit).
const std::filesystem::path& groundTruthSurfacePly() {
  static const std::filesystem::path path = [] {
    SynthSpec spec;
    spec.object.shape = "echinite";
    spec.material = makeMesoMaterial("leather");
    writePly(surfacePlyPath(), makeGroundTruth(spec).surface);
    return surfacePlyPath();
  }();
  return path;
}

void BM_ReadMesh(benchmark::State& state) {
  const std::string path = groundTruthSurfacePly().string();
  size_t vertices = 0;
  for (auto _ : state) {
    if (state.range(0) == 0) {
      vertices = readMesh(path).vertexCount();
    } else {
      Assimp::Importer importer;
      const aiScene* scene = importer.ReadFile(path, aiProcess_Triangulate | aiProcess_JoinIdenticalVertices);
      vertices = scene && scene->mNumMeshes ? scene->mMeshes[0]->mNumVertices : 0;
    }
    benchmark::DoNotOptimize(vertices);
  }
  state.counters["vertices"] = double(vertices);
  state.SetLabel(state.range(0) == 0 ? "readMesh" : "assimp JoinIdenticalVertices");
}
BENCHMARK(BM_ReadMesh)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

int main(int argc, char** argv) {
  for (int i = 1; i < argc; ++i) {
    if (std::strncmp(argv[i], "--write-bunny-copy=", 19) == 0) {
      dome::writePly(argv[i] + 19, decimatedPerturbedCopy(bunny(), 60, 0.002));
      return 0;
    }
  }
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  std::error_code ignored;
  std::filesystem::remove(surfacePlyPath(), ignored);
  return 0;
}
