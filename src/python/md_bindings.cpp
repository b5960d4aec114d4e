// The MD side of the Python module (gas, compress, prepare, triax, run_scene): bound by the MD
// part of issue 17; nothing yet.
#include "bindings.hpp"

namespace qg::python {

void bind_md(py::module_& /*m*/) {}

}  // namespace qg::python
