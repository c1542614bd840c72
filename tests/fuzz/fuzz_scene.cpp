// Feeds the input, as the text of a scene file, to loadSceneFile
// (render/scene_file.h), which the renderer reads outside JSON through. The
// file lies alone in a scratch folder, so relative mesh and texture paths
// find nothing.
#include "dome/render/scene_file.h"
#include "fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const auto path = dome::fuzz::scratchFolder() / "scene.json";
  dome::fuzz::writeFile(path, dome::fuzz::asText(data, size));
  dome::fuzz::expectOnlyInputError([&] { dome::render::loadSceneFile(path); });
  return 0;
}
