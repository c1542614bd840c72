// Feeds the input to acquire's manifest reading (acquire/manifest.h): the
// Manifest constructor's replay of manifest.json and manifest.journal, and
// checkManifest. The first byte picks the file(s) the rest becomes, modulo
// 3: 0 manifest.json, 1 manifest.journal, 2 both, split at the first NUL.
#include "dome/acquire/manifest.h"
#include "fuzz_support.h"

#include <filesystem>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  const int which = data[0] % 3;
  std::string_view rest = dome::fuzz::asText(data + 1, size - 1);
  std::string_view jsonText, journalText;
  if (which == 2) {
    const size_t cut = rest.find('\0');
    jsonText = rest.substr(0, cut);
    journalText = cut == std::string_view::npos ? std::string_view() : rest.substr(cut + 1);
  } else {
    (which == 1 ? journalText : jsonText) = rest;
  }
  // A fresh capture folder each time: a file left from the input before
  // would make the run depend on the order of inputs.
  const auto folder = dome::fuzz::scratchFolder() / "capture";
  std::filesystem::remove_all(folder);
  std::filesystem::create_directories(folder);
  if (which != 1) dome::fuzz::writeFile(folder / "manifest.json", jsonText);
  if (which != 0) dome::fuzz::writeFile(folder / "manifest.journal", journalText);
  dome::fuzz::expectOnlyInputError([&] {
    dome::acquire::Manifest manifest(folder);
    for (const auto& entry : manifest.entries()) (void)manifest.has(entry.camera, entry.light);
  });
  dome::fuzz::expectOnlyInputError([&] { dome::acquire::checkManifest(folder); });
  return 0;
}
