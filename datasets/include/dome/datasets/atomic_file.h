// Outputs are written to a temporary name beside the destination and renamed
// into place when complete, so an interrupted run never leaves a file that
// looks finished.
#pragma once
#include <filesystem>
#include <string>

namespace dome {

// A temporary path in the same folder that keeps the destination's extension
// (image writers pick the format by it): "dir/.name.partial-<pid>-<n>.ext".
std::filesystem::path partialPathFor(const std::filesystem::path& destination);
// Rename `partial` onto `destination` (same file system, so it is atomic).
void commitPartial(const std::filesystem::path& partial, const std::filesystem::path& destination);
// Write a whole text or binary file atomically; creates parent folders.
void writeFileAtomically(const std::filesystem::path& destination, const std::string& contents);
std::string readFile(const std::filesystem::path& path);  // InputError names the file

}  // namespace dome
