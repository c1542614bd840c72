// The message a bad input gets: tests compare it whole or look for the file,
// key and place in it.
#pragma once
#include "dome/datasets/error.h"

#include <string>

namespace dome::test {

// The message of the InputError that f() throws, or "" when f returns.
template <class F>
std::string inputErrorOf(F&& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

}  // namespace dome::test
