// State, Cell, Material and the state functions (read_state, write_state, info) for Python.
//
// The arrays of a State are numpy views into its C++ vectors, without a copy: each view holds a
// reference to the Python State object, which keeps the State alive as long as a view exists.
// Writing through a view changes the State. A view is valid while the State keeps its grain
// and contact counts (no function of the module resizes a State in place).
#include "bindings.hpp"

#include "quasigran/core/state.hpp"
#include "quasigran/io/state_io.hpp"
#include "quasigran/study/state_jobs.hpp"

#include <fstream>
#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include <cstddef>
#include <cstdio>
#include <string>
#include <vector>

namespace qg::python {

namespace {

// A writable view of `count` rows of `cols` values of type T, `stride` bytes apart, kept alive by
// `owner`. cols == 0: a 1-d array.
template <class T>
py::array view(const py::object& owner, T* data, std::size_t count, std::size_t cols, std::size_t stride) {
  static T dummy{};  // numpy wants a pointer even for zero rows; it is never read
  T* p = count ? data : &dummy;
  using I = py::ssize_t;
  if (cols == 0) return py::array_t<T>(std::vector<I>{I(count)}, std::vector<I>{I(stride)}, p, owner);
  return py::array_t<T>(std::vector<I>{I(count), I(cols)}, std::vector<I>{I(stride), I(sizeof(T))}, p, owner);
}

py::array vec3_view(const py::object& owner, std::vector<Vec3>& v) {
  static_assert(sizeof(Vec3) == 3 * sizeof(double), "Vec3 must be three packed doubles");
  return view(owner, v.empty() ? nullptr : v.front().data(), v.size(), 3, sizeof(Vec3));
}

// The contacts of a State as strided views into its std::vector<Contact>.
struct ContactsView {
  py::object owner;  // the Python State
  std::vector<Contact>& contacts() const { return owner.cast<State&>().contacts; }
  // Byte offset of a member inside Contact (Contact holds an Eigen vector, so offsetof is not
  // guaranteed; the offset is measured on an instance).
  template <class M>
  static std::size_t offset(M Contact::*member) {
    static const Contact probe{};
    return static_cast<std::size_t>(reinterpret_cast<const char*>(&(probe.*member)) -
                                    reinterpret_cast<const char*>(&probe));
  }
  template <class T, class M>
  py::array field(M Contact::*member, std::size_t cols) const {
    auto& c = contacts();
    char* base = c.empty() ? nullptr : reinterpret_cast<char*>(c.data()) + offset(member);
    return view(owner, reinterpret_cast<T*>(base), c.size(), cols, sizeof(Contact));
  }
};

void bind_cell_material(py::module_& m) {
  py::class_<Cell>(m, "Cell", "orthorhombic periodic cell: edge lengths L and reference lengths L0 [m]")
      .def_property_readonly(
          "L", [](py::object self) { return view(self, self.cast<Cell&>().L.data(), 3, 0, sizeof(double)); },
          "edge lengths [m] (a writable view)")
      .def_property_readonly(
          "L0", [](py::object self) { return view(self, self.cast<Cell&>().L0.data(), 3, 0, sizeof(double)); },
          "reference lengths [m], eps_a = (L0_1 - L_1) / L0_1 (a writable view)")
      .def_property_readonly("volume", &Cell::volume)
      .def("to_dict", [](const Cell& c) {
        py::dict d;
        d["L"] = py::make_tuple(c.L[0], c.L[1], c.L[2]);
        d["L0"] = py::make_tuple(c.L0[0], c.L0[1], c.L0[2]);
        return d;
      });
  py::class_<Material>(m, "Material", "grain material and contact damping (SPEC §1)")
      .def(py::init<>())
      .def_readwrite("E", &Material::E, "Young modulus of the grains [Pa]")
      .def_readwrite("nu", &Material::nu, "Poisson ratio")
      .def_readwrite("mu", &Material::mu, "Coulomb friction coefficient")
      .def_readwrite("density", &Material::density, "[kg/m^3]")
      .def_readwrite("zeta", &Material::zeta, "normal viscous damping, fraction of critical")
      .def("to_dict", [](const Material& x) {
        py::dict d;
        d["E"] = x.E;
        d["nu"] = x.nu;
        d["mu"] = x.mu;
        d["density"] = x.density;
        d["zeta"] = x.zeta;
        return d;
      });
}

void bind_contacts(py::module_& m) {
  py::class_<ContactsView>(m, "Contacts", "the contacts of a State as numpy views (M rows)")
      .def("__len__", [](const ContactsView& v) { return v.contacts().size(); })
      .def_property_readonly("i", [](const ContactsView& v) { return v.field<int>(&Contact::i, 0); },
                             "first grain (int32, i < j)")
      .def_property_readonly("j", [](const ContactsView& v) { return v.field<int>(&Contact::j, 0); },
                             "second grain (int32)")
      .def_property_readonly("deflection", [](const ContactsView& v) { return v.field<double>(&Contact::h, 0); },
                             "normal deflection h > 0 [m]")
      .def_property_readonly("fn", [](const ContactsView& v) { return v.field<double>(&Contact::fn, 0); },
                             "normal force [N]")
      .def_property_readonly("ft", [](const ContactsView& v) { return v.field<double>(&Contact::ft, 3); },
                             "tangential force (M x 3) [N]")
      .def_property_readonly("sliding", [](const ContactsView& v) { return v.field<bool>(&Contact::sliding, 0); },
                             "at the Coulomb limit at the last update (bool)");
}

}  // namespace

void bind_state(py::module_& m) {
  bind_cell_material(m);
  bind_contacts(m);
  py::class_<State>(m, "State", "a packing: grains, contacts, cell, material (quasigran/core/state.hpp)")
      .def(py::init<>())
      .def("__len__", [](const State& s) { return s.grains.size(); })
      .def("copy", [](const State& s) { return State(s); }, "an independent copy")
      .def("resized_copy", [](const State& s, std::size_t grains, std::size_t contacts) {
            State out = s;
            out.grains.resize(grains);
            out.contacts.resize(contacts);
            return out;
          }, py::arg("grains"), py::arg("contacts"),
          "a copy with `grains` grains and `contacts` contacts (kept where they exist, zero after): "
          "to build a state through the views (a new State, so no view of this one is invalidated)")
      .def("__repr__", [](const State& s) {
        char buf[160];
        std::snprintf(buf, sizeof buf, "<quasigran.State: %zu grains, %zu contacts, cell %.6g x %.6g x %.6g m>",
                      s.grains.size(), s.contacts.size(), s.cell.L[0], s.cell.L[1], s.cell.L[2]);
        return std::string(buf);
      })
      .def_property_readonly("positions", [](py::object self) { return vec3_view(self, self.cast<State&>().grains.x); },
                             "centre positions (N x 3) [m], folded into the cell")
      .def_property_readonly("radii", [](py::object self) {
            auto& r = self.cast<State&>().grains.r;
            return view(self, r.data(), r.size(), 0, sizeof(double));
          }, "radii (N) [m]")
      .def_property_readonly("velocities", [](py::object self) { return vec3_view(self, self.cast<State&>().grains.v); },
                             "velocities relative to the affine field (N x 3) [m/s]")
      .def_property_readonly("spins", [](py::object self) { return vec3_view(self, self.cast<State&>().grains.w); },
                             "angular velocities (N x 3) [1/s]")
      .def_property_readonly("contacts", [](py::object self) { return ContactsView{self}; })
      .def_property_readonly("cell", [](State& s) -> Cell& { return s.cell; }, py::return_value_policy::reference_internal)
      .def_property("material", [](State& s) -> Material& { return s.material; },
                    [](State& s, const Material& x) { s.material = x; }, py::return_value_policy::reference_internal)
      .def_readwrite("time", &State::time, "simulated time [s]")
      .def_readwrite("size_distribution", &State::size_distribution,
                     "the size distribution the grains were drawn from (text form; empty when not recorded)");

  m.def("read_state", [](const std::string& path, bool validate) {
        if (validate) return read_state(path);
        std::ifstream in(path);
        if (!in) throw Error(path + ": cannot open for reading");
        return read_native(in, path);
      }, py::arg("path"), py::arg("validate") = true, py::call_guard<py::gil_scoped_release>(),
        "native .state or LAMMPS data file, detected by content; validated (validate=False: a native "
        "state with only its line checks, e.g. one whose grains overlap deeply)");
  m.def("write_state", [](const State& s, const std::string& path) {
        py::gil_scoped_release nogil;
        write_state(s, path);
      }, py::arg("state"), py::arg("path"), "format from the extension: .state, .data/.lmp, .dump, .vtk (atomic)");
  m.def("validate_state", &validate_state, py::arg("state"));
  m.def("info", [](const State& s) { return to_python(study::run_info(s).summary); }, py::arg("state"),
        "what `quasigran info --json` prints, as a dict");
}

}  // namespace qg::python
