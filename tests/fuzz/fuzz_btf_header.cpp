// Feeds the input as the header.json of a BTF file (btf/btf_file.h) whose
// .npy arrays are valid: the first byte picks the folder (raw, or one codec's
// compressed form; btf_seed.h), the rest is the header. Then btfFileKind,
// btfFileInfo with verification, and readBtf + BtfReader or
// readCompressedBtf + decodeCompressed, as `dome-btf info` and the readers
// of every stage call them.
#include "btf_seed.h"
#include "fuzz_support.h"

#include "dome/btf/btf_file.h"
#include "dome/btf/codec.h"

#include <algorithm>

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  dome::fuzz::writeSeedBtfs(dome::fuzz::scratchFolder());
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace dome::btf;
  if (size == 0) return 0;
  const auto& names = dome::fuzz::seedBtfNames();
  const auto folder = dome::fuzz::seedBtfPath(dome::fuzz::scratchFolder(), names[data[0] % names.size()]);
  dome::fuzz::writeFile(folder / "header.json", dome::fuzz::asText(data + 1, size - 1));
  dome::fuzz::expectOnlyInputError([&] { btfFileInfo(folder, true); });
  dome::fuzz::expectOnlyInputError([&] {
    if (btfFileKind(folder) == "raw") {
      const Btf btf = readBtf(folder);
      BtfReader reader(folder);
      const size_t texels = size_t(reader.width()) * size_t(reader.height());
      if (texels != btf.texelCount()) dome::fuzz::broken("BtfReader and readBtf disagree on the texel count");
      reader.readTexels(0, std::min<size_t>(texels, 2));
    } else {
      decodeCompressed(readCompressedBtf(folder));
    }
  });
  return 0;
}
