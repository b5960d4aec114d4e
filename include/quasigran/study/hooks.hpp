#pragma once
// What a caller of a study job (the command-line tool, the Python module) hands it: where its
// progress goes and the flag that stops it. A job forwards both to the solvers it runs; an unset
// member means "no reports" / "never stopped".
#include <atomic>
#include <functional>

#include <nlohmann/json.hpp>

namespace qg::study {

struct Hooks {
  // One progress report as a JSON object: "stage" names what is running ("static path",
  // "compress", "triax", ...), the other keys are that stage's figures. The CLI prints it on one
  // stderr line; Python passes it to the user's callback as a dict.
  std::function<void(const nlohmann::json&)> on_progress;
  // Raised by a signal handler (SIGINT/SIGTERM in the CLI, Ctrl-C in Python); the solvers poll it
  // and stop at their next check, leaving what they have (unfinished states).
  const std::atomic<bool>* stop = nullptr;
};

}  // namespace qg::study
