// Feeds the input, as the bytes of a PLY file, to parsePly
// (datasets/ply_reader.h), the in-memory form of the strict reader every
// PLY mesh from outside goes through; a mesh it returns is checked against
// the reader's promises (indices in range, finite values).
#include "dome/datasets/ply_reader.h"
#include "fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  dome::fuzz::expectOnlyInputError(
      [&] { dome::fuzz::checkMesh(dome::parsePly(dome::fuzz::asText(data, size), "fuzz.ply")); });
  return 0;
}
