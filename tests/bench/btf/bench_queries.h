// What btf_eval_bench times its materials on: the LPCA models, the query
// sets and the renderer's GGX conductor that the BTF is compared with.
//   random    uv, wo and wi uniformly random (4096 queries): the worst case
//             for the caches;
//   render    the queries a path tracer made, recorded once: the integrator
//             of dome_render (next-event estimation + material sampling,
//             MIS) rendering a 48 x 48 image of a UV sphere with the LPCA
//             BTF under an HDR map, 4 samples per pixel in scanline order;
//             each material lookup in call order;
//   vertices  the same lookups per path vertex, as the integrator asks for
//             them: the light sample's direction and the material sample's
//             together (Material::evaluatePdfSample), or one alone.
#pragma once
#include <Eigen/Core>

#include <cstdint>
#include <vector>

#ifdef DOME_BTF_BENCH_WITH_RENDER
#include "dome/btf/btf_file.h"
#include "dome/btf/lpca_evaluator.h"
#include "dome/render/material.h"

#include <memory>
#endif

namespace dome::btf::bench {

// n directions with z uniform in [0.1, 1] and uniform azimuth.
std::vector<Eigen::Vector3f> directions(int n, uint64_t seed);

#ifdef DOME_BTF_BENCH_WITH_RENDER
namespace render = dome::render;

struct Query {
  render::ShadingPoint sp;
  render::Vec3 wo, wi;
};
using QuerySet = std::vector<Query>;

// One path vertex's lookups: wi[0] and, when count is 2, wi[1], at one
// shading point and wo.
struct VertexQuery {
  render::ShadingPoint sp;
  render::Vec3 wo;
  render::Vec3 wi[2];
  int count = 1;
};
using VertexSet = std::vector<VertexQuery>;

// LPCA K 16, C 8 (5 iterations) of the synthetic BTF of size x size texels
// over the first `rings` Bonn rings (10: 151 x 151 directions, 23 MB of
// half blocks). The material is the same at every size; the texels are
// finer: 2 x 2 bilinear footprints span 2.07 clusters on average at 32 x 32
// texels, 1.34 at 128 x 128 (the demo's measured BTF, 128 x 128: 1.44).
std::shared_ptr<const CompressedBtf> lpcaBtf(int rings, int size = 32);
const std::shared_ptr<const CompressedBtf>& lpca151();  // lpcaBtf(10), built once
// lpcaBtf(10, 128), built once: about 90 s and 7.5 GB of memory on 2 cores.
const std::shared_ptr<const CompressedBtf>& lpca151Atlas128();

const QuerySet& randomQueries();
const QuerySet& renderQueries();
const VertexSet& renderVertices();  // the lookups of renderQueries(), per vertex

std::shared_ptr<const render::Material> ggx();
// The BTF material of c (cosine sampling: evaluate() does not use tables).
std::shared_ptr<const render::Material> lpcaMaterial(
    const std::shared_ptr<const CompressedBtf>& c, LpcaEvaluator::TexelFilter filter,
    LpcaEvaluator::DirectionFilter directions = LpcaEvaluator::DirectionFilter::Interpolate);
#endif

}  // namespace dome::btf::bench
