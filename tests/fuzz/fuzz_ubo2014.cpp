// Feeds the input, as a Bonn .btf file (written to a scratch folder: the
// reader takes a path), to readUbo2014 (btf/ubo2014.h), and what it accepts
// to compressedFromUbo, the conversion `dome-btf import` makes of it.
#include "dome/btf/ubo2014.h"
#include "fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const auto path = dome::fuzz::scratchFolder() / "input.btf";
  dome::fuzz::writeFile(path, dome::fuzz::asText(data, size));
  dome::fuzz::expectOnlyInputError([&] {
    const dome::btf::UboBtf ubo = dome::btf::readUbo2014(path);
    dome::btf::compressedFromUbo(ubo, path.string());
  });
  return 0;
}
