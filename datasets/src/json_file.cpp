#include "dome/datasets/json_file.h"

#include "dome/datasets/atomic_file.h"
#include "dome/datasets/error.h"

namespace dome {

nlohmann::json readJsonFile(const std::filesystem::path& path) {
  const std::string text = readFile(path);
  try {
    return nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {  // parse errors, and numbers past double's range (1e999)
    throw InputError(path.string() + ": not valid JSON: " + e.what());
  }
}

}  // namespace dome
