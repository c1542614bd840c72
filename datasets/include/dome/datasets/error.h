// Errors shared by every stage. InputError is bad input (a file, key or id the
// user gave is wrong): tools exit with code 2 for it, 1 for any other failure.
#pragma once
#include <stdexcept>
#include <string>

namespace dome {

class InputError : public std::runtime_error {
 public:
  explicit InputError(const std::string& what) : std::runtime_error(what) {}
};

}  // namespace dome
