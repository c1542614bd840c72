// Feeds the input, parsed as JSON text, to rigFromJson
// (datasets/capture.h), the reader of a capture's rig.json; inputs that are
// not JSON are left out (readJsonFile refuses them before rigFromJson).
// A rig it accepts must survive jsonFromRig and a second read, and its image
// pattern must expand for its cameras and lights.
#include "dome/datasets/capture.h"
#include "fuzz_support.h"

#include <nlohmann/json.hpp>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const nlohmann::json json = nlohmann::json::parse(dome::fuzz::asText(data, size), nullptr, false);
  if (json.is_discarded()) return 0;
  dome::fuzz::expectOnlyInputError([&] {
    const dome::Rig rig = dome::rigFromJson(json, "rig.json");
    // What was accepted once is accepted again (the writers' output is read back).
    try {
      dome::rigFromJson(dome::jsonFromRig(rig), "rig.json (written back)");
    } catch (const dome::InputError& e) {
      std::fprintf(stderr, "%s\n", e.what());
      dome::fuzz::broken("a rig read from rig.json is refused once written back");
    }
    if (!rig.cameras.empty() && !rig.lights.empty())
      dome::expandImagePattern(rig.images.pattern, rig.cameras.front().id, rig.lights.back().id);
  });
  return 0;
}
