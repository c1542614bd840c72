// The small BTF files the BTF fuzz target reads its header beside, written
// with the project's own writers: one raw and one per codec that encodes
// quickly. fuzz_seeds writes their header.json files as the seed corpus;
// fuzz_btf_header writes the same files at start-up, so a header from the
// corpus names arrays that are there with the checksums it records.
#pragma once
#include "dome/btf/btf.h"
#include "dome/btf/btf_file.h"
#include "dome/btf/codec.h"

#include <filesystem>
#include <string>
#include <vector>

namespace dome::fuzz {

// The folder kinds, in the order the first input byte picks them.
inline const std::vector<std::string>& seedBtfNames() {
  static const std::vector<std::string> names = {"raw", "pca", "perview", "lpca", "fmf"};
  return names;
}

// 2 x 2 texels, 3 lights, 2 views: big enough for every codec, small enough
// that reading it costs little next to the header parse.
inline btf::Btf seedBtf() {
  btf::DirectionLayout lights, views;
  lights.directions = {{0, 0, 1}, {0.6f, 0, 0.8f}, {0, 0.6f, 0.8f}};
  views.directions = {{0, 0, 1}, {0.8f, 0, 0.6f}};
  btf::Btf b = btf::makeBtf(2, 2, lights, views);
  for (size_t t = 0; t < b.texelCount(); ++t)
    for (size_t v = 0; v < b.viewCount(); ++v)
      for (size_t l = 0; l < b.lightCount(); ++l)
        b.setRgb(t, v, l, Eigen::Vector3f(0.1f + 0.1f * t, 0.2f + 0.05f * v, 0.3f + 0.02f * l));
  return b;
}

inline std::filesystem::path seedBtfPath(const std::filesystem::path& folder, const std::string& name) {
  return folder / (name + ".btf");
}

inline void writeSeedBtfs(const std::filesystem::path& folder) {
  const btf::Btf complete = seedBtf();
  btf::Btf withMissing = complete;
  withMissing.missing.assign(complete.texelCount() * complete.entriesPerTexel(), 0);
  withMissing.missing[1] = uint8_t(btf::MissingReason::Occluded);
  withMissing.missing[7] = uint8_t(btf::MissingReason::Shadowed);
  btf::writeBtf(seedBtfPath(folder, "raw"), withMissing);
  const nlohmann::json params[] = {{{"components", 2}},
                                   {{"components", 2}},
                                   {{"clusters", 2}, {"components", 1}},
                                   {{"components", 2}}};
  for (size_t i = 1; i < seedBtfNames().size(); ++i) {
    const std::string& codec = seedBtfNames()[i];
    btf::writeCompressedBtf(seedBtfPath(folder, codec), btf::makeCodec(codec, params[i - 1])->encode(complete));
  }
}

}  // namespace dome::fuzz
