// The MD jobs for Python: gas, compress, prepare, triax (quasigran/study/md_jobs.hpp). The keyword
// arguments reach C++ as the command's option words (quasigran/__init__.py writes
// strain_max=0.01 as "--strain-max 0.01") and are parsed by the command's own CLI11 options
// (apps/commands/md_options.hpp): Python accepts what the CLI accepts, reads every number the
// way the CLI does, and refuses a bad value with the CLI's message (as quasigran.Error).
#include "bindings.hpp"

#include "commands/md_options.hpp"
#include "quasigran/io/state_io.hpp"
#include "quasigran/study/scene.hpp"

#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include <algorithm>

namespace qg::python {

namespace {

// The CLI11 options of one MD command, bound to `o`; --out as the command has it (required by
// compress and prepare; optional from Python for gas, which then only returns the state).
template <class Options>
void add_options(CLI::App& app, Options& o);
template <>
void add_options(CLI::App& app, study::GasOptions& o) {
  cli::add_gas_options(&app, o);
  app.add_option("--out", o.out);
}
template <>
void add_options(CLI::App& app, study::CompressOptions& o) {
  cli::add_compress_options(&app, o);
  app.add_option("--out", o.out)->required();
}
template <>
void add_options(CLI::App& app, study::PrepareOptions& o) {
  cli::add_prepare_options(&app, o);
  app.add_option("--out", o.out)->required();
}
template <>
void add_options(CLI::App& app, study::TriaxOptions& o) {
  cli::add_triax_options(&app, o);
}

// The options from the words; a CLI11 error becomes qg::Error with the CLI's message.
template <class Options>
Options parse(const char* command, std::vector<std::string> words) {
  CLI::App app{command};
  app.set_help_flag();
  Options o;
  add_options(app, o);
  std::reverse(words.begin(), words.end());  // CLI11's order for a vector of arguments
  try {
    app.parse(words);
  } catch (const CLI::ParseError& e) {
    throw Error(e.what());
  }
  return o;
}

// The keyword names of a command (option names with '-' -> '_') and which of them are flags.
template <class Options>
py::dict keywords(const char* command) {
  CLI::App app{command};
  app.set_help_flag();
  Options o;
  add_options(app, o);
  py::dict d;
  for (const CLI::Option* opt : app.get_options())
    for (std::string name : opt->get_lnames()) {
      std::replace(name.begin(), name.end(), '-', '_');
      d[py::str(name)] = py::bool_(opt->get_expected_max() == 0);  // a flag takes no value
    }
  return d;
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
  m.def("run_scene", [](const std::string& path, const py::object& progress) {
    const study::SceneOutcome o = run_job(progress, [&](const study::Hooks& h) { return study::run_scene(path, h); });
    py::dict d;
    d["job"] = o.job;
    d["exit_status"] = o.status;
    d["summary"] = to_python(o.summary);
    return d;
  }, py::arg("path"), py::arg("progress") = py::none());
  m.def("md_keywords", [](const std::string& command) {
    if (command == "gas") return keywords<study::GasOptions>("gas");
    if (command == "compress") return keywords<study::CompressOptions>("compress");
    if (command == "prepare") return keywords<study::PrepareOptions>("prepare");
    if (command == "triax") return keywords<study::TriaxOptions>("triax");
    throw Error("md_keywords: no MD command '" + command + "'");
  }, py::arg("command"), "the keyword arguments of an MD command: name -> is a flag");
  m.def("gas", [](const std::vector<std::string>& words) {
    const auto o = parse<study::GasOptions>("gas", words);
    auto r = run_job(py::none(), [&](const study::Hooks& h) { return study::run_gas(o, h); });
    return result_dict(r);
  }, py::arg("words"));
  m.def("compress", [](const State& s, const std::vector<std::string>& words, const py::object& progress) {
    const auto o = parse<study::CompressOptions>("compress", words);
    auto r = run_job(progress, [&](const study::Hooks& h) { return study::run_compress(s, o, h); });
    py::dict d = result_dict(r);
    d["state_file"] = r.state_file;
    return d;
  }, py::arg("state"), py::arg("words"), py::arg("progress") = py::none());
  m.def("prepare", [](const std::vector<std::string>& words, const py::object& progress) {
    const auto o = parse<study::PrepareOptions>("prepare", words);
    auto r = run_job(progress, [&](const study::Hooks& h) { return study::run_prepare(o, h); });
    py::dict d = result_dict(r);
    py::list files;
    for (const auto& p : r.prepared) files.append(p.file);
    d["files"] = files;
    return d;
  }, py::arg("words"), py::arg("progress") = py::none());
  m.def("triax", [](const State& s, const std::string& input, const std::vector<std::string>& words,
                    const py::object& progress) {
    const auto o = parse<study::TriaxOptions>("triax", words);
    auto r = run_job(progress, [&](const study::Hooks& h) { return study::run_triax(s, input, o, h); });
    py::dict d = result_dict(r);
    d["end_reason"] = md::to_string(r.md.end);
    return d;
  }, py::arg("state"), py::arg("input"), py::arg("words"), py::arg("progress") = py::none());
}

}  // namespace qg::python
