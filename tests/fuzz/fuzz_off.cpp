// Feeds the input, as the bytes of an OFF file, to parseOff
// (datasets/off_reader.h), the in-memory form of the strict OFF reader; a
// mesh it returns is checked against the reader's promises.
#include "dome/datasets/off_reader.h"
#include "fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  dome::fuzz::expectOnlyInputError(
      [&] { dome::fuzz::checkMesh(dome::parseOff(dome::fuzz::asText(data, size), "fuzz.off")); });
  return 0;
}
