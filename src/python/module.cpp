// The extension module `_quasigran`: the error type, JSON conversion and one bind_<area>() per
// binding file (bindings.hpp).
#include "bindings.hpp"

#include "quasigran/core/types.hpp"

#include <pybind11/numpy.h>

namespace qg::python {

py::dict records_dict(const study::Table& t) {
  py::dict d;
  for (const study::Column& c : t.columns) d[py::str(c.name)] = py::array_t<double>(c.values.size(), c.values.data());
  return d;
}

py::object to_python(const nlohmann::json& j) {
  using T = nlohmann::json::value_t;
  switch (j.type()) {
    case T::null:
    case T::discarded:
      return py::none();
    case T::boolean:
      return py::bool_(j.get<bool>());
    case T::number_integer:
      return py::int_(j.get<std::int64_t>());
    case T::number_unsigned:
      return py::int_(j.get<std::uint64_t>());
    case T::number_float:
      return py::float_(j.get<double>());
    case T::string:
      return py::str(j.get_ref<const std::string&>());
    case T::array: {
      py::list out;
      for (const auto& x : j) out.append(to_python(x));
      return out;
    }
    case T::object: {
      py::dict out;
      for (auto it = j.begin(); it != j.end(); ++it) out[py::str(it.key())] = to_python(it.value());
      return out;
    }
    case T::binary:
      break;
  }
  throw Error("to_python: a JSON value of an unsupported type (binary)");
}

}  // namespace qg::python

PYBIND11_MODULE(_quasigran, m) {
  namespace py = pybind11;
  m.doc() = "Quasigran's C++ library; use the package quasigran, which wraps it (docs/python.md)";
  // qg::Error (bad file, bad option value, state out of bounds) -> quasigran.Error, a ValueError.
  py::register_exception<qg::Error>(m, "Error", PyExc_ValueError);
  qg::python::bind_state(m);
  qg::python::bind_statics(m);
  qg::python::bind_md(m);
}
