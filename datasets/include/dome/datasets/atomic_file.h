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

// The same, durable across a power loss: the file's data reach the disk
// before the rename, and the folder's entry after it (fsync of both). For
// what a journal or a resumed run trusts (a real dome's images and
// manifest); bulk outputs that can be made again skip the cost.
void commitPartialDurably(const std::filesystem::path& partial, const std::filesystem::path& destination);
void writeFileDurably(const std::filesystem::path& destination, const std::string& contents);
std::string readFile(const std::filesystem::path& path);  // InputError names the file

}  // namespace dome
