// The static solver's jobs for Python: moduli, static_path, indeterminacy, capacity
// (quasigran/study/statics_jobs.hpp, indeterminacy_jobs.hpp). The Options structs are bound
// field by field with the library's defaults; quasigran/__init__.py sets them from keyword
// arguments and wraps the results.
#include "bindings.hpp"

#include "quasigran/study/indeterminacy_jobs.hpp"
#include "quasigran/study/statics_jobs.hpp"

#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/stl.h>

namespace qg::python {

namespace {

// A table's columns as a dict of numpy arrays (copies), in CSV order.
py::dict engineering(const statics::EngineeringModuli& e) {
  py::dict d;
  d["defined"] = e.defined;
  d["young"] = py::make_tuple(e.young[0], e.young[1], e.young[2]);
  d["poisson"] = py::make_tuple(e.poisson[0], e.poisson[1], e.poisson[2]);
  d["E_m"] = e.E_m;
  d["nu_m"] = e.nu_m;
  d["bulk"] = e.bulk;
  d["shear"] = e.shear;
  d["shear_normal"] = e.shear_normal;
  return d;
}

void bind_moduli(py::module_& m) {
  py::class_<study::ModuliOptions>(m, "ModuliOptions")
      .def(py::init<>())
      .def_readwrite("diagonal", &study::ModuliOptions::diagonal)
      .def_readwrite("regularization", &study::ModuliOptions::regularization);
  m.def("moduli", [](const State& s, const study::ModuliOptions& o) {
    study::ModuliJobResult r = run_job(py::none(), [&](const study::Hooks& h) { return study::run_moduli(s, o, h); });
    py::dict d;
    d["summary"] = to_python(r.summary);
    d["C"] = r.result.C;
    d["C_voigt"] = r.result.C_voigt;
    d["exact"] = engineering(r.result.exact);
    d["voigt"] = engineering(r.result.voigt);
    d["mechanism"] = r.result.mechanism;
    d["exit_status"] = r.exit_status;
    return d;
  });
}

void bind_static_path(py::module_& m) {
  using O = study::StaticPathOptions;
  py::class_<O>(m, "StaticPathOptions")
      .def(py::init<>())
      .def_readwrite("path", &O::path)
      .def_readwrite("control", &O::control)
      .def_readwrite("q_max", &O::q_max)
      .def_readwrite("dq", &O::dq)
      .def_readwrite("increments", &O::increments)
      .def_readwrite("deps", &O::deps)
      .def_readwrite("unload_at", &O::unload_at)
      .def_readwrite("stress_only", &O::stress_only)
      .def_readwrite("tolerance", &O::tolerance)
      .def_readwrite("max_increments", &O::max_increments)
      .def_readwrite("relax_steps", &O::relax_steps)
      .def_readwrite("relax_inertia", &O::relax_inertia)
      .def_readwrite("crossing", &O::crossing)
      .def_readwrite("stability", &O::stability)
      .def_readwrite("preconditioner", &O::preconditioner)
      .def_readwrite("law_substeps", &O::law_substeps)
      .def_readwrite("out", &O::out)
      .def_readwrite("state_out", &O::state_out);
  m.def("static_path", [](const State& s, const O& o, const py::object& progress) {
    study::StaticPathJobResult r =
        run_job(progress, [&](const study::Hooks& h) { return study::run_static_path(s, o, h); });
    py::dict d;
    d["summary"] = to_python(r.summary);
    d["records"] = records_dict(r.records);
    d["final_state"] = statics::with_touching_contacts(std::move(r.result.final_state));
    d["exit_status"] = r.exit_status;
    return d;
  }, py::arg("state"), py::arg("options"), py::arg("progress") = py::none());
}

void bind_indeterminacy(py::module_& m) {
  using O = study::IndeterminacyOptions;
  py::class_<O>(m, "IndeterminacyOptions")
      .def(py::init<>())
      .def_readwrite("statuses", &O::statuses)
      .def_readwrite("all_sticking", &O::all_sticking)
      .def_readwrite("stress_rows", &O::stress_rows)
      .def_readwrite("tol", &O::tol)
      .def_readwrite("bins", &O::bins)
      .def_readwrite("csv", &O::csv)
      .def_readwrite("mobilization", &O::mobilization)
      .def_readwrite("no_distance", &O::no_distance)
      .def_readwrite("all_contacts", &O::all_contacts)
      .def_readwrite("block_tol", &O::block_tol);
  // states: State objects; names: their "state" keys (paths where read from one).
  m.def("indeterminacy", [](const std::vector<const State*>& states, const std::vector<std::string>& names,
                            const O& o, const py::object& progress) {
    study::IndeterminacyJobResult r =
        run_job(progress, [&](const study::Hooks& h) { return study::run_indeterminacy(states, names, o, h); });
    return to_python(r.summary);
  }, py::arg("states"), py::arg("names"), py::arg("options"), py::arg("progress") = py::none());

  using C = study::CapacityOptions;
  py::class_<C>(m, "CapacityOptions")
      .def(py::init<>())
      .def_readwrite("pressure", &C::pressure)
      .def_readwrite("ipopt_print_level", &C::ipopt_print_level)
      .def_readwrite("max_iter", &C::max_iter)
      .def_readwrite("critical_contacts", &C::critical_contacts)
      .def_readwrite("out", &C::out);
  m.def("capacity", [](const State& s, const std::string& name, const C& o, const py::object& progress) {
    study::CapacityJobResult r =
        run_job(progress, [&](const study::Hooks& h) { return study::run_capacity(s, name, o, h); });
    if (!r.error.empty()) throw Error(r.error);
    return to_python(r.summary);
  }, py::arg("state"), py::arg("name"), py::arg("options"), py::arg("progress") = py::none());
}

}  // namespace

void bind_statics(py::module_& m) {
  bind_moduli(m);
  bind_static_path(m);
  bind_indeterminacy(m);
}

}  // namespace qg::python
