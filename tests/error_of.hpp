#pragma once
// The message of the qg::Error a call throws, for tests that check the exact words.
#include "quasigran/core/types.hpp"

#include <string>

namespace qg::tests {

// The message of the qg::Error that `f` throws ("" when it throws none).
template <class F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

}  // namespace qg::tests
