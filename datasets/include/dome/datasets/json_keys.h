// Refusing keys a reader does not know. A JSON reader that looks up only the
// keys it wants ignores a misspelt one ("albdo", "fov") and silently uses the
// default in its place: a wrong render, or a wrong dome, with no error. The
// files people write by hand (scene files, dome descriptions, response
// curves, colour targets, ground-truth materials: datasets/README.md) check
// every object against the keys its reader knows. Files other programs
// write and later versions may extend (the capture format) do not.
#pragma once
#include <nlohmann/json_fwd.hpp>

#include <initializer_list>
#include <string>
#include <vector>

namespace dome {

// Throws InputError "<where>: unknown key "k"" when `object` (an object;
// anything else is left to the reader) has a key not in `known`, with the
// nearest known key as a suggestion when one is close and the known keys
// listed otherwise.
void requireKnownKeys(const nlohmann::json& object, const std::vector<std::string>& known, const std::string& where);
void requireKnownKeys(const nlohmann::json& object, std::initializer_list<const char*> known, const std::string& where);

}  // namespace dome
