#pragma once
// The message of a bad option value, shared by the jobs (src/study/*_jobs.cpp): it names the
// command-line option, so that the CLI and Python report the same thing.
#include "quasigran/core/types.hpp"

#include <sstream>
#include <string>

namespace qg::study::detail {

// Throws Error "<option>: value must be <what> (got <value>)".
[[noreturn]] inline void bad_value(const char* option, const std::string& what, double value) {
  std::ostringstream msg;
  msg << option << ": value must be " << what << " (got " << value << ")";
  throw Error(msg.str());
}

}  // namespace qg::study::detail
