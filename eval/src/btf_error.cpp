#include "dome/eval/btf_error.h"

#include "dome/btf/btf_file.h"
#include "dome/btf/codec.h"
#include "dome/datasets/error.h"
#include "dome/datasets/ray_caster.h"
#include "dome/eval/ground_truth_material.h"
#include "dome/eval/point_mesh_distance.h"
#include "dome/render/frame.h"
#include "dome/render/materials.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <numeric>
#include <optional>

namespace fs = std::filesystem;
using nlohmann::json;

namespace dome::eval {

std::vector<int> chartsFromUvMesh(const TriangleMesh& uvMesh) {
  // Union-find over vertices: triangles join their three vertices.
  std::vector<int> parent(uvMesh.positions.size());
  std::iota(parent.begin(), parent.end(), 0);
  auto find = [&](int v) {
    while (parent[size_t(v)] != v) v = parent[size_t(v)] = parent[size_t(parent[size_t(v)])];
    return v;
  };
  for (const auto& t : uvMesh.triangles) {
    int a = find(t[0]), b = find(t[1]), c = find(t[2]);
    parent[size_t(b)] = a;
    parent[size_t(find(c))] = a;
  }
  std::vector<int> idOfRoot(parent.size(), -1), charts(uvMesh.triangles.size());
  int next = 0;
  for (size_t f = 0; f < uvMesh.triangles.size(); ++f) {
    int root = find(uvMesh.triangles[f][0]);
    if (idOfRoot[size_t(root)] < 0) idOfRoot[size_t(root)] = next++;
    charts[f] = idOfRoot[size_t(root)];
  }
  return charts;
}

btf::TexelSurface texelSurfaceFromUvMesh(const TriangleMesh& uvMesh, int width, int height, int gutter) {
  if (uvMesh.uvs.size() != uvMesh.positions.size()) throw InputError("uv mesh: no texture coordinates per vertex");
  return btf::computeTexelSurface(uvMesh, chartsFromUvMesh(uvMesh), width, height, gutter);
}

struct GroundTruthBtf::Impl {
  TriangleMesh mesh;
  MesoMaterial material;
  GroundTruthBtfOptions options;
  std::vector<Eigen::Vector3f> tangents;  // per triangle dp/du, as the renderer computes it
  PointMeshDistance closest;
  RayCaster caster;

  Impl(const TriangleMesh& m, MesoMaterial mat, GroundTruthBtfOptions o)
      : mesh(m), material(std::move(mat)), options(o), closest(m), caster(m) {
    if (mesh.normals.size() != mesh.positions.size()) mesh.normals.clear();
    for (auto& n : mesh.normals) {
      float len = n.norm();
      n = len > 0 ? Eigen::Vector3f(n / len) : Eigen::Vector3f::UnitZ();
    }
    tangents = computeTriangleTangents(mesh);
  }

  // The truth of one texel into `out` ([view][light][rgb] floats).
  void texel(const btf::TexelSurface& texels, size_t k, const btf::DirectionLayout& lights,
             const btf::DirectionLayout& views, float* out) const {
    const size_t L = lights.size(), V = views.size();
    std::fill(out, out + 3 * L * V, 0.f);
    Eigen::Vector3f p = texels.position(k);
    ClosestPoint c = closest.closest(p.cast<double>());
    if (!c.valid()) return;
    const auto& tri = mesh.triangles[size_t(c.triangle)];
    Eigen::Vector3f a = mesh.positions[size_t(tri[0])], b = mesh.positions[size_t(tri[1])],
                    d = mesh.positions[size_t(tri[2])];
    Eigen::Vector3f q = c.point.cast<float>();
    Eigen::Vector3f ng = (b - a).cross(d - a);
    float area2 = ng.norm();
    if (!(area2 > 0)) return;
    ng /= area2;
    // Barycentrics of q (on the triangle, so the sub-areas are enough).
    float b1 = (q - a).cross(d - a).dot(ng) / area2, b2 = (b - a).cross(q - a).dot(ng) / area2;
    float b0 = 1 - b1 - b2;
    Eigen::Vector3f ns = ng;
    if (!mesh.normals.empty()) {
      Eigen::Vector3f n = b0 * mesh.normals[size_t(tri[0])] + b1 * mesh.normals[size_t(tri[1])] +
                          b2 * mesh.normals[size_t(tri[2])];
      if (n.norm() > 0) ns = n.normalized();
    }
    render::Frame frame = render::shadingFrame(ns, tangents[size_t(c.triangle)]);
    render::PlasticLobes lobes = lobesFromSvbrdf(material.svbrdf(q.cast<double>()));
    Eigen::Vector3f origin = q + ng * (options.rayOffset + rayEpsilon(q));

    // Directions in world, and whether q is open toward each.
    auto prepare = [&](const btf::DirectionLayout& layout, std::vector<Eigen::Vector3f>& local,
                       std::vector<uint8_t>& open) {
      local.resize(layout.size());
      open.assign(layout.size(), 0);
      for (size_t i = 0; i < layout.size(); ++i) {
        const Eigen::Vector3f& w = layout.directions[i];
        Eigen::Vector3f world =
            (texels.tangent(k) * w.x() + texels.bitangent(k) * w.y() + texels.normal(k) * w.z()).normalized();
        local[i] = frame.toLocal(world);
        bool above = local[i].z() > 0 && world.dot(ng) > 0;
        open[i] = above && (!options.visibility || !caster.occluded(origin, world));
      }
    };
    std::vector<Eigen::Vector3f> wl, wv;
    std::vector<uint8_t> lit, seen;
    prepare(lights, wl, lit);
    prepare(views, wv, seen);
    for (size_t v = 0; v < V; ++v) {
      if (!seen[v]) continue;
      for (size_t l = 0; l < L; ++l) {
        if (!lit[l]) continue;
        render::RGB rho = render::evaluatePlastic(lobes, wv[v], wl[l]);
        float* o = out + 3 * (v * L + l);
        for (int ch = 0; ch < 3; ++ch) o[ch] = rho[ch];
      }
    }
  }
};

GroundTruthBtf::GroundTruthBtf(const TriangleMesh& surface, MesoMaterial material, GroundTruthBtfOptions options)
    : impl_(std::make_unique<Impl>(surface, std::move(material), options)) {
  if (surface.triangles.empty()) throw InputError("ground-truth surface: no triangles");
}
GroundTruthBtf::~GroundTruthBtf() = default;

double GroundTruthBtf::distanceTo(const Eigen::Vector3f& p) const { return impl_->closest.closest(p.cast<double>()).distance; }

btf::Btf GroundTruthBtf::texelRange(const btf::TexelSurface& texels, size_t first, size_t count,
                                    const btf::DirectionLayout& lights, const btf::DirectionLayout& views) const {
  btf::Btf out = btf::makeBtf(int(count), 1, lights, views);
  const size_t E = out.entriesPerTexel(), D = out.dimension();
  out.missing.assign(count * E, 0);
#pragma omp parallel
  {
    std::vector<float> values(D);
#pragma omp for schedule(dynamic, 4)
    for (long long i = 0; i < (long long)count; ++i) {
      size_t k = first + size_t(i);
      if (texels.kindOf(k) == btf::TexelKind::Empty) {
        std::fill(out.missing.begin() + long(size_t(i) * E), out.missing.begin() + long(size_t(i + 1) * E), 1);
        continue;
      }
      impl_->texel(texels, k, lights, views, values.data());
      uint16_t* dst = out.values.data() + size_t(i) * D;
      for (size_t j = 0; j < D; ++j) dst[j] = btf::floatToHalf(values[j]);
    }
  }
  if (std::none_of(out.missing.begin(), out.missing.end(), [](uint8_t m) { return m != 0; })) out.missing.clear();
  return out;
}

btf::Btf GroundTruthBtf::atlas(const btf::TexelSurface& texels, const btf::DirectionLayout& lights,
                               const btf::DirectionLayout& views) const {
  btf::Btf range = texelRange(texels, 0, texels.size(), lights, views);
  range.width = texels.width;
  range.height = texels.height;
  return range;
}

json toJson(const EntryError& e) {
  auto finite = [](double v) { return std::isfinite(v) ? json(v) : json(nullptr); };
  return {{"entries", e.entries},         {"rmse", e.rmse},
          {"relative_error", finite(e.relative)}, {"psnr", finite(e.psnr)},
          {"peak", e.peak},               {"mean_reference", e.meanReference},
          {"mean_test", e.meanTest}};
}

void EntryErrorSum::merge(const EntryErrorSum& o) {
  sumSquaredError_ += o.sumSquaredError_;
  sumSquaredReference_ += o.sumSquaredReference_;
  sumReference_ += o.sumReference_;
  sumTest_ += o.sumTest_;
  peak_ = std::max(peak_, o.peak_);
  values_ += o.values_;
}

EntryError EntryErrorSum::result() const {
  EntryError e;
  e.entries = values_ / 3;
  if (values_ == 0) return e;
  double n = double(values_);
  e.rmse = std::sqrt(sumSquaredError_ / n);
  e.relative = sumSquaredReference_ > 0 ? std::sqrt(sumSquaredError_ / sumSquaredReference_) : std::nan("");
  e.peak = peak_;
  e.psnr = e.rmse > 0 && peak_ > 0 ? 20 * std::log10(double(peak_) / e.rmse) : std::numeric_limits<double>::infinity();
  e.meanReference = sumReference_ / n;
  e.meanTest = sumTest_ / n;
  return e;
}

std::vector<uint8_t> selectEntries(size_t texels, size_t entriesPerTexel, const std::vector<uint8_t>& missing,
                                   const std::vector<uint8_t>& texelUsed, EntrySet set) {
  std::vector<uint8_t> selected(texels * entriesPerTexel, 0);
  for (size_t t = 0; t < texels; ++t) {
    if (!texelUsed.empty() && !texelUsed[t]) continue;
    for (size_t e = t * entriesPerTexel; e < (t + 1) * entriesPerTexel; ++e) {
      bool isMissing = !missing.empty() && missing[e] != 0;
      selected[e] = set == EntrySet::All || (set == EntrySet::Missing) == isMissing;
    }
  }
  return selected;
}

void accumulate(const btf::Btf& reference, const btf::Btf& test, const std::vector<uint8_t>& selected,
                EntryErrorSum& sum) {
  if (reference.values.size() != test.values.size() || selected.size() * 3 != reference.values.size())
    throw std::invalid_argument("accumulate: BTF chunks of different shapes");
  for (size_t e = 0; e < selected.size(); ++e)
    if (selected[e])
      for (int c = 0; c < 3; ++c)
        sum.add(btf::halfToFloat(reference.values[3 * e + size_t(c)]), btf::halfToFloat(test.values[3 * e + size_t(c)]));
}

EntryError compareEntries(const btf::Btf& reference, const btf::Btf& test, const btf::Btf& maskSource, EntrySet set,
                          const std::vector<uint8_t>& texelUsed) {
  EntryErrorSum sum;
  accumulate(reference, test,
             selectEntries(maskSource.texelCount(), maskSource.entriesPerTexel(), maskSource.missing, texelUsed, set),
             sum);
  return sum.result();
}

namespace {

// A raw BTF file read texel range by texel range, or a compressed one decoded whole.
class BtfSource {
 public:
  BtfSource(const fs::path& path, const btf::BtfReader& like) : path_(path) {
    if (btf::btfFileKind(path) == "raw") {
      reader_.emplace(path);
      check(reader_->width(), reader_->height(), reader_->lights(), reader_->views(), like);
    } else {
      decoded_ = btf::decodeCompressed(btf::readCompressedBtf(path));
      check(decoded_.width, decoded_.height, decoded_.lights, decoded_.views, like);
    }
  }
  btf::Btf texels(size_t first, size_t count) const {
    if (reader_) return reader_->readTexels(first, count);
    btf::Btf out = btf::makeBtf(int(count), 1, decoded_.lights, decoded_.views);
    size_t D = decoded_.dimension(), E = decoded_.entriesPerTexel();
    std::copy(decoded_.values.begin() + long(first * D), decoded_.values.begin() + long((first + count) * D),
              out.values.begin());
    if (!decoded_.missing.empty())
      out.missing.assign(decoded_.missing.begin() + long(first * E), decoded_.missing.begin() + long((first + count) * E));
    return out;
  }

 private:
  void check(int w, int h, const btf::DirectionLayout& lights, const btf::DirectionLayout& views,
             const btf::BtfReader& like) const {
    if (w != like.width() || h != like.height())
      throw InputError(path_.string() + ": atlas " + std::to_string(w) + " x " + std::to_string(h) +
                       " differs from the measured BTF's " + std::to_string(like.width()) + " x " +
                       std::to_string(like.height()));
    if (!btf::sameDirections(lights, like.lights()) || !btf::sameDirections(views, like.views()))
      throw InputError(path_.string() + ": light or view directions differ from the measured BTF's");
  }
  fs::path path_;
  std::optional<btf::BtfReader> reader_;
  btf::Btf decoded_;
};

}  // namespace

json evaluateBtfStages(const GroundTruthBtf& truth, const btf::TexelSurface& texels, const BtfStageInputs& in,
                       ProgressBar* progress) {
  btf::BtfReader measured(in.measured);
  if (measured.width() != texels.width || measured.height() != texels.height)
    throw InputError(in.measured.string() + ": atlas " + std::to_string(measured.width()) + " x " +
                     std::to_string(measured.height()) + " differs from the uv mesh's texel grid " +
                     std::to_string(texels.width) + " x " + std::to_string(texels.height));
  std::optional<BtfSource> completed, compressed;
  if (!in.completed.empty()) completed.emplace(in.completed, measured);
  if (!in.compressed.empty()) compressed.emplace(in.compressed, measured);
  std::optional<btf::BtfStreamWriter> writer;
  if (!in.truthOut.empty()) writer.emplace(in.truthOut, measured.width(), measured.height(), measured.lights(), measured.views());

  const size_t N = texels.size();
  std::vector<uint8_t> used(N, 0);
  size_t usedTexels = 0, emptyTexels = 0;
  double distanceSum = 0, distanceMax = 0;
  for (size_t k = 0; k < N; ++k) {
    btf::TexelKind kind = texels.kindOf(k);
    emptyTexels += kind == btf::TexelKind::Empty;
    used[k] = kind == btf::TexelKind::Interior || kind == btf::TexelKind::Edge ||
              (in.includeGutter && kind == btf::TexelKind::Gutter);
    if (!used[k]) continue;
    ++usedTexels;
    double d = truth.distanceTo(texels.position(k));
    distanceSum += d, distanceMax = std::max(distanceMax, d);
  }

  EntryErrorSum measuredTruth, completedMissing, completedPresent, completedAll, compressedMeasured, compressedTruth;
  // The missing set splits in two: entries of texels the capture saw at least once (hidden by occlusion,
  // shadowing or the dome's coverage) and texels it never saw (no entry to complete from).
  EntryErrorSum completedMissingSeen, completedUnseen;
  // And the seen texels' missing entries by the reason the mask records (btf.h: uncovered, occluded, ...).
  std::array<EntryErrorSum, btf::kMissingReasonCount> completedByReason;
  size_t unseenTexels = 0;
  const size_t chunk = std::max<size_t>(1, in.chunkTexels);
  for (size_t first = 0; first < N; first += chunk) {
    size_t count = std::min(chunk, N - first);
    btf::Btf t = truth.texelRange(texels, first, count, measured.lights(), measured.views());
    if (writer) writer->write(count, t.values.data(), t.missing.empty() ? nullptr : t.missing.data());
    btf::Btf m = measured.readTexels(first, count);
    std::vector<uint8_t> chunkUsed(used.begin() + long(first), used.begin() + long(first + count));
    size_t E = m.entriesPerTexel();
    std::vector<uint8_t> present = selectEntries(count, E, m.missing, chunkUsed, EntrySet::Present);
    accumulate(t, m, present, measuredTruth);
    if (completed) {
      btf::Btf c = completed->texels(first, count);
      accumulate(t, c, selectEntries(count, E, m.missing, chunkUsed, EntrySet::Missing), completedMissing);
      std::vector<uint8_t> usedSeen(chunkUsed), usedUnseen(count, 0);
      for (size_t i = 0; i < count; ++i) {
        bool seen = m.missing.empty() || std::any_of(m.missing.begin() + long(i * E), m.missing.begin() + long((i + 1) * E),
                                                     [](uint8_t x) { return x == 0; });
        usedUnseen[i] = chunkUsed[i] && !seen;
        usedSeen[i] = chunkUsed[i] && seen;
        unseenTexels += usedUnseen[i];
      }
      accumulate(t, c, selectEntries(count, E, m.missing, usedSeen, EntrySet::Missing), completedMissingSeen);
      // One pass, each entry into its reason's sum (bytes no reason names are left out).
      if (!m.missing.empty())
        for (size_t i = 0; i < count; ++i)
          if (usedSeen[i])
            for (size_t e = i * E; e < (i + 1) * E; ++e)
              if (const uint8_t r = m.missing[e]; r != 0 && r < btf::kMissingReasonCount)
                for (int ch = 0; ch < 3; ++ch)
                  completedByReason[r].add(btf::halfToFloat(t.values[3 * e + size_t(ch)]),
                                           btf::halfToFloat(c.values[3 * e + size_t(ch)]));
      accumulate(t, c, selectEntries(count, E, m.missing, usedUnseen, EntrySet::Missing), completedUnseen);
      accumulate(t, c, present, completedPresent);
      accumulate(t, c, selectEntries(count, E, m.missing, chunkUsed, EntrySet::All), completedAll);
    }
    if (compressed) {
      btf::Btf z = compressed->texels(first, count);
      accumulate(m, z, present, compressedMeasured);
      accumulate(t, z, selectEntries(count, E, m.missing, chunkUsed, EntrySet::All), compressedTruth);
    }
    if (progress) progress->advance(count);
  }
  if (writer) writer->commit();

  json out{{"truth",
            {{"texels", N},
             {"evaluated_texels", usedTexels},
             {"empty_texels", emptyTexels},
             {"gutter_included", in.includeGutter},
             {"lights", measured.lights().size()},
             {"views", measured.views().size()},
             {"surface_distance_mean", usedTexels ? distanceSum / double(usedTexels) : 0.0},
             {"surface_distance_max", distanceMax}}},
           {"measured_vs_truth", toJson(measuredTruth.result())}};
  if (!in.truthOut.empty()) out["truth"]["file"] = in.truthOut.string();
  if (completed) {
    out["completed_vs_truth_missing"] = toJson(completedMissing.result());
    out["completed_vs_truth_missing_seen"] = toJson(completedMissingSeen.result());
    out["completed_vs_truth_unseen"] = toJson(completedUnseen.result());
    json byReason = json::object();
    for (int r = 1; r < btf::kMissingReasonCount; ++r)
      if (completedByReason[size_t(r)].count() > 0)
        byReason[btf::missingReasonName(btf::MissingReason(r))] = toJson(completedByReason[size_t(r)].result());
    out["completed_vs_truth_missing_seen_by_reason"] = byReason;
    out["truth"]["unseen_texels"] = unseenTexels;
    out["completed_vs_truth_present"] = toJson(completedPresent.result());
    out["completed_vs_truth"] = toJson(completedAll.result());
  }
  if (compressed) {
    out["compressed_vs_measured"] = toJson(compressedMeasured.result());
    out["compressed_vs_truth"] = toJson(compressedTruth.result());
  }
  return out;
}

btf::Btf completeTexels(const fs::path& measuredPath, const btf::TexelSurface& texels) {
  btf::BtfReader measured(measuredPath);
  if (measured.width() != texels.width || measured.height() != texels.height)
    throw InputError(measuredPath.string() + ": atlas differs from the uv mesh's texel grid");
  std::vector<uint16_t> values;
  size_t count = 0;
  const size_t chunk = 256;
  for (size_t first = 0; first < texels.size(); first += chunk) {
    size_t n = std::min(chunk, texels.size() - first);
    btf::Btf m = measured.readTexels(first, n);
    size_t D = m.dimension(), E = m.entriesPerTexel();
    for (size_t i = 0; i < n; ++i) {
      btf::TexelKind kind = texels.kindOf(first + i);
      if (kind != btf::TexelKind::Interior && kind != btf::TexelKind::Edge) continue;
      if (!m.missing.empty() && std::any_of(m.missing.begin() + long(i * E), m.missing.begin() + long((i + 1) * E),
                                            [](uint8_t x) { return x != 0; }))
        continue;
      values.insert(values.end(), m.values.begin() + long(i * D), m.values.begin() + long((i + 1) * D));
      ++count;
    }
  }
  btf::Btf out = btf::makeBtf(int(count), 1, measured.lights(), measured.views());
  out.values = std::move(values);
  return out;
}

}  // namespace dome::eval
