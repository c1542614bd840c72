// Writes the seed corpora made with the project's own writers (binary PLY,
// rig.json, BTF headers, UBO2014 files, manifests) into
// tests/fuzz/corpus/<target>/: `fuzz_seeds CORPUS_DIR`. The hand-written
// seeds (OFF, scene files, ascii PLY) are committed as they are. Rerun after
// a writer's format changes, and commit what changes.
#include "btf_seed.h"

#include "dome/acquire/manifest.h"
#include "dome/btf/ubo2014.h"
#include "dome/datasets/capture.h"
#include "dome/datasets/mesh.h"
#include "dome/datasets/shapes.h"

#include <nlohmann/json.hpp>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <unistd.h>

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

void save(const fs::path& path, const std::string& bytes) {
  fs::create_directories(path.parent_path());
  std::ofstream(path, std::ios::binary | std::ios::trunc) << bytes;
}

std::string load(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

dome::Rig seedRig() {
  dome::Rig rig;
  rig.name = "fuzz seed";
  for (int i = 0; i < 2; ++i) {
    dome::Camera c;
    c.id = 10 + i;
    c.width = 64;
    c.height = 48;
    c.K << 80, 0, 32, 0, 80, 24, 0, 0, 1;
    c.t = Eigen::Vector3d(0, 0, 1.5);
    if (i == 1) {
      c.distortion = {0.01, -0.002, 0, 0, 0};
      c.flash = 1;
    }
    rig.cameras.push_back(c);
  }
  dome::Light point, directional;
  point.id = 1;
  point.position = Eigen::Vector3d(0.5, 0, 1);
  directional.id = 2;
  directional.type = dome::Light::Type::Directional;
  directional.direction = Eigen::Vector3d(0, 0.6, 0.8);
  rig.lights = {point, directional};
  return rig;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: fuzz_seeds CORPUS_DIR\n");
    return 2;
  }
  const fs::path corpus = argv[1];

  // PLY: binary meshes as writePly writes them, with and without attributes.
  dome::TriangleMesh box = dome::makeBox(Eigen::Vector3d::Zero(), Eigen::Vector3d::Ones());
  fs::create_directories(corpus / "fuzz_ply");
  dome::writePly(corpus / "fuzz_ply" / "box.ply", box);
  dome::TriangleMesh sphere = dome::makeIcosphere(1, 1);
  sphere.normals = dome::computeVertexNormals(sphere);
  sphere.uvs.assign(sphere.positions.size(), Eigen::Vector2f(0.25f, 0.75f));
  sphere.colors.assign(sphere.positions.size(), Eigen::Vector3f(0.2f, 0.4f, 0.6f));
  dome::writePly(corpus / "fuzz_ply" / "sphere_attributes.ply", sphere);

  // rig.json: two cameras (one with distortion and a flash), both light types, sRGB images.
  dome::Rig rig = seedRig();
  save(corpus / "fuzz_rig_json" / "two_cameras.json", dome::jsonFromRig(rig).dump(1));
  rig.images.encoding = dome::Encoding::Srgb;
  rig.images.scale = 2;
  rig.images.pattern = "img/{camera}_{light:02}.png";
  rig.lights.resize(1);
  save(corpus / "fuzz_rig_json" / "srgb_pattern.json", dome::jsonFromRig(rig).dump());

  // BTF headers: the first byte picks the folder the target reads the header in.
  const fs::path scratch = fs::temp_directory_path() / ("dome-fuzz-seeds-" + std::to_string(::getpid()));
  fs::create_directories(scratch);
  dome::fuzz::writeSeedBtfs(scratch);
  const auto& names = dome::fuzz::seedBtfNames();
  for (size_t i = 0; i < names.size(); ++i)
    save(corpus / "fuzz_btf_header" / (names[i] + ".json"),
         std::string(1, char(i)) + load(dome::fuzz::seedBtfPath(scratch, names[i]) / "header.json"));

  // UBO2014: DFMF files of the seed BTF with half and float factors.
  const dome::btf::Btf btf = dome::fuzz::seedBtf();
  for (int scalar : {2, 4}) {
    const fs::path path = corpus / "fuzz_ubo2014" / ("dfmf_f" + std::to_string(scalar) + ".btf");
    fs::create_directories(path.parent_path());
    dome::btf::writeUbo2014(path, dome::btf::uboFromBtf(btf, 2, 1, scalar));
  }
  fs::remove_all(scratch);

  // Manifests: the first byte says which file(s) (fuzz_manifest.cpp).
  dome::acquire::ManifestEntry a, b;
  a.camera = 1, a.light = 2, a.file = "images/c001/l002.exr", a.bytes = 3;
  a.sha256 = "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad";  // of "abc"
  a.time = "2026-01-02T03:04:05Z", a.serial = "SN1", a.settings = {{"iso", "100"}, {"shutter", "1/60"}};
  b = a;
  b.light = 3, b.file = "images/c001/l003.exr", b.recovered = true;
  json manifest{{"format", "dome-capture-manifest"}, {"version", 1}, {"images", {dome::acquire::jsonFromManifestEntry(a)}},
                {"missing", {{{"camera", 2}, {"light", 1}, {"reason", "camera down"}}}}, {"down_cameras", {2}}};
  const std::string journal = dome::acquire::jsonFromManifestEntry(b).dump() + "\n" + "{\"camera\": 1, \"li";
  save(corpus / "fuzz_manifest" / "manifest.json", std::string(1, '\0') + manifest.dump(1));
  save(corpus / "fuzz_manifest" / "journal_torn.txt", std::string(1, '\1') + journal);
  save(corpus / "fuzz_manifest" / "both.txt", std::string(1, '\2') + manifest.dump() + std::string(1, '\0') + journal);
  return 0;
}
