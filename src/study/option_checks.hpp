#pragma once
// The checks of option values, shared by the jobs (src/study/*_jobs.cpp): the message names the
// command-line option, so that the CLI and Python report the same thing. The CLI's parser only
// reads the words; these are the one place a value is judged.
#include "quasigran/core/types.hpp"

#include <sstream>
#include <string>

namespace qg::study::detail {

// Throws Error "<option>: value must be <what> (got <value>)".
template <class T>
[[noreturn]] void bad_value(const char* option, const std::string& what, T value) {
  std::ostringstream msg;
  msg << option << ": value must be " << what << " (got " << value << ")";
  throw Error(msg.str());
}

template <class T>
void require_positive(const char* option, T v) {
  if (!(v > 0)) bad_value(option, "positive", v);
}

template <class T>
void require_non_negative(const char* option, T v) {
  if (!(v >= 0)) bad_value(option, "non-negative", v);
}

// lo <= v <= hi, else "<option>: value must be in [lo, hi] (got v)".
template <class T>
void require_in(const char* option, T v, T lo, T hi) {
  if (!(v >= lo && v <= hi)) {
    std::ostringstream range;
    range << "in [" << lo << ", " << hi << "]";
    bad_value(option, range.str(), v);
  }
}

}  // namespace qg::study::detail
