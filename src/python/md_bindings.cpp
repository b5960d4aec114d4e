// The MD jobs for Python: gas, compress, prepare, triax (quasigran/study/md_jobs.hpp). As the
// static solver's (statics_bindings.cpp), the jobs' Options structs are bound field by field with
// the library's defaults; quasigran/__init__.py sets them from keyword arguments, and the jobs
// check the values, refusing a bad one with the CLI's message (as quasigran.Error).
#include "bindings.hpp"

#include "quasigran/io/state_io.hpp"
#include "quasigran/study/md_jobs.hpp"
#include "quasigran/study/scene.hpp"

#include <pybind11/numpy.h>
#include <pybind11/stl.h>

namespace qg::python {

namespace {

void bind_md_options(py::module_& m) {
  using G = study::GasOptions;
  py::class_<G>(m, "GasOptions")
      .def(py::init<>())
      .def_readwrite("grains", &G::grains)
      .def_readwrite("solid_fraction", &G::solid_fraction)
      .def_readwrite("seed", &G::seed)
      .def_readwrite("diameter", &G::diameter)
      .def_readwrite("size_distribution", &G::size_distribution)
      .def_readwrite("out", &G::out);
  using C = study::CompressOptions;
  py::class_<C>(m, "CompressOptions")
      .def(py::init<>())
      .def_readwrite("pressure", &C::pressure)
      .def_readwrite("mu", &C::mu)
      .def_readwrite("zeta", &C::zeta)
      .def_readwrite("max_steps", &C::max_steps)
      .def_readwrite("control_inertia", &C::control_inertia)
      .def_readwrite("control_gain", &C::control_gain)
      .def_readwrite("dt_safety", &C::dt_safety)
      .def_readwrite("ncc", &C::ncc)
      .def_readwrite("out", &C::out);
  using P = study::PrepareOptions;
  py::class_<P>(m, "PrepareOptions")
      .def(py::init<>())
      .def_readwrite("protocol", &P::protocol)
      .def_readwrite("grains", &P::grains)
      .def_readwrite("seeds", &P::seeds)
      .def_readwrite("pressures", &P::pressures)
      .def_readwrite("max_steps", &P::max_steps)
      .def_readwrite("size_distribution", &P::size_distribution)
      .def_readwrite("out", &P::out);
  using T = study::TriaxOptions;
  py::class_<T>(m, "TriaxOptions")
      .def(py::init<>())
      .def_readwrite("inertia", &T::inertia)
      .def_readwrite("strain_max", &T::strain_max)
      .def_readwrite("reverse_at", &T::reverse_at)
      .def_readwrite("pressure", &T::pressure)
      .def_readwrite("zeta", &T::zeta)
      .def_readwrite("mu", &T::mu)
      .def_readwrite("ncc", &T::ncc)
      .def_readwrite("record_strain", &T::record_strain)
      .def_readwrite("control_bandwidth", &T::control_bandwidth)
      .def_readwrite("max_steps", &T::max_steps)
      .def_readwrite("out", &T::out)
      .def_readwrite("state_out", &T::state_out)
      .def_readwrite("state_at_reversal", &T::state_at_reversal)
      .def_readwrite("save_states_every", &T::save_states_every)
      .def_readwrite("save_states_at", &T::save_states_at)
      .def_readwrite("save_states_prefix", &T::save_states_prefix)
      .def_readwrite("relax_saved_states", &T::relax_saved_states);
}

// What every MD result carries to the Python layer.
py::dict result_dict(study::JobResult& r) {
  py::dict d;
  d["summary"] = to_python(r.summary);
  d["records"] = records_dict(r.records);
  d["state"] = py::cast(std::move(r.state));
  d["exit_status"] = r.exit_status;
  return d;
}

}  // namespace

void bind_md(py::module_& m) {
  bind_md_options(m);
  m.def("run_scene", [](const std::string& path, const py::object& progress) {
    const study::SceneOutcome o = run_job(progress, [&](const study::Hooks& h) { return study::run_scene(path, h); });
    py::dict d;
    d["job"] = o.job;
    d["exit_status"] = o.status;
    d["summary"] = to_python(o.summary);
    return d;
  }, py::arg("path"), py::arg("progress") = py::none());
  m.def("gas", [](const study::GasOptions& o) {
    auto r = run_job(py::none(), [&](const study::Hooks& h) { return study::run_gas(o, h); });
    return result_dict(r);
  }, py::arg("options"));
  m.def("compress", [](const State& s, const study::CompressOptions& o, const py::object& progress) {
    auto r = run_job(progress, [&](const study::Hooks& h) { return study::run_compress(s, o, h); });
    py::dict d = result_dict(r);
    d["state_file"] = r.state_file;
    return d;
  }, py::arg("state"), py::arg("options"), py::arg("progress") = py::none());
  m.def("prepare", [](const study::PrepareOptions& o, const py::object& progress) {
    auto r = run_job(progress, [&](const study::Hooks& h) { return study::run_prepare(o, h); });
    py::dict d = result_dict(r);
    py::list files;
    for (const auto& p : r.prepared) files.append(p.file);
    d["files"] = files;
    return d;
  }, py::arg("options"), py::arg("progress") = py::none());
  m.def("triax", [](const State& s, const std::string& input, const study::TriaxOptions& o,
                    const py::object& progress) {
    auto r = run_job(progress, [&](const study::Hooks& h) { return study::run_triax(s, input, o, h); });
    py::dict d = result_dict(r);
    d["end_reason"] = md::to_string(r.md.end);
    return d;
  }, py::arg("state"), py::arg("input"), py::arg("options"), py::arg("progress") = py::none());
}

}  // namespace qg::python
