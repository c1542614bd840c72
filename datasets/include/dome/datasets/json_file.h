// Reading a JSON file (rig.json, a scene file, a dome description, a
// response curve ...): every reader of the toolkit refuses a missing or
// unparsable file with the same message, naming the file.
#pragma once
#include <nlohmann/json.hpp>

#include <filesystem>

namespace dome {

// The JSON value in `path`. InputError "<path>: cannot open file", or
// "<path>: not valid JSON: <the parser's message, with line and column>".
nlohmann::json readJsonFile(const std::filesystem::path& path);

}  // namespace dome
