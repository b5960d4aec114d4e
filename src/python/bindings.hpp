#pragma once
// The Python extension `_quasigran` (docs/python.md), split by area: module.cpp defines the
// module and calls one bind_<area>() per file. The pure-Python layer quasigran/__init__.py builds
// the public API (keyword arguments, result classes) on these bindings.
//
// Shared here: JSON -> Python conversion, and run_job(), which runs a library job with the GIL
// released, Ctrl-C turned into the job's stop flag, and progress reports forwarded to a Python
// callable.
#include "quasigran/study/hooks.hpp"
#include "quasigran/study/table.hpp"

#include <pybind11/pybind11.h>

#include <atomic>
#include <csignal>
#include <signal.h>
#include <exception>
#include <mutex>
#include <stdexcept>
#include <optional>
#include <string>
#include <utility>

#include <nlohmann/json.hpp>

namespace qg::python {

namespace py = pybind11;

void bind_state(py::module_& m);
void bind_statics(py::module_& m);
void bind_md(py::module_& m);

// Exact conversion: integers stay int, doubles stay float, objects become dicts (keys in the JSON's order),
// null becomes None.
py::object to_python(const nlohmann::json& j);

// A job's CSV table as Python's `records`: column name -> numpy array (a copy).
py::dict records_dict(const study::Table& t);

// The stop flag of the job that runs now (one job at a time). Raised by the SIGINT handler
// run_job installs, or when the progress callback raised. Lock-free, so a signal handler may
// store to it.
inline std::atomic<bool> g_stop{false};
extern "C" inline void on_sigint(int) { g_stop = true; }

// Runs job(hooks) with the GIL released. During the call SIGINT sets the stop flag (the library
// polls it and stops at its next check, leaving what it has, as the CLI does) and the previous
// handler (Python's) is restored afterwards. When `progress` is a callable, each report is passed
// to it as a dict, the GIL taken for the call; an exception it raises stops the job and is
// re-raised here after the job returned. After an interrupt, KeyboardInterrupt is raised once the
// job returned (its files written). Otherwise an exception of the job propagates (qg::Error
// becomes quasigran.Error, module.cpp).
// One job at a time: a second call (from another thread, or from a progress callback) while a
// job runs raises RuntimeError instead of sharing its stop flag.
inline std::mutex g_job_mutex;

template <class Job>
auto run_job(const py::object& progress, Job&& job) {
  std::unique_lock<std::mutex> one_at_a_time(g_job_mutex, std::try_to_lock);
  if (!one_at_a_time.owns_lock())
    throw std::runtime_error("quasigran: another call of the module is running (one at a time per process)");
  std::optional<py::error_already_set> callback_error;
  g_stop = false;
  study::Hooks hooks;
  hooks.stop = &g_stop;
  if (!progress.is_none()) {
    hooks.on_progress = [&callback_error, &progress](const nlohmann::json& event) {
      py::gil_scoped_acquire gil;
      if (callback_error) return;  // it failed before: the job is stopping
      try {
        progress(to_python(event));
      } catch (py::error_already_set& e) {
        callback_error = std::move(e);
        g_stop = true;
      }
    };
  }
  using Result = decltype(job(hooks));
  std::optional<Result> result;
  std::exception_ptr failure;
  {
    struct sigaction handler {}, previous {};
    handler.sa_handler = on_sigint;
    sigemptyset(&handler.sa_mask);
    sigaction(SIGINT, &handler, &previous);
    {
      py::gil_scoped_release nogil;
      try {
        result.emplace(job(hooks));
      } catch (...) {
        failure = std::current_exception();
      }
    }
    sigaction(SIGINT, &previous, nullptr);
  }
  const bool stopped = g_stop.exchange(false);
  if (callback_error) throw std::move(*callback_error);
  if (stopped) {
    PyErr_SetNone(PyExc_KeyboardInterrupt);
    throw py::error_already_set();
  }
  if (failure) std::rethrow_exception(failure);
  return std::move(*result);
}

}  // namespace qg::python
