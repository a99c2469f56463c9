// The module _prefmarl: errors, the registry, and the conversions the other parts share.
#include <filesystem>
#include <limits>

#include "bindings.hpp"
#include "prefmarl/core/logging.hpp"
#include "prefmarl/core/plugin_loader.hpp"
#include "prefmarl/core/registry.hpp"
#include "prefmarl/core/version.hpp"

namespace prefmarl::python {

bool PathExists(const std::string& path) {
  std::error_code ec;
  return std::filesystem::exists(path, ec);
}

namespace {

// Python's own text of a float: the shortest that reads back to the same double.
std::string FloatText(const py::handle& value) { return py::repr(value).cast<std::string>(); }

YAML::Node ScalarFromPython(const py::handle& handle, const std::string& where) {
  const auto value = py::reinterpret_borrow<py::object>(handle);
  if (py::isinstance<py::bool_>(value)) return YAML::Node(value.cast<bool>() ? "true" : "false");
  if (py::isinstance<py::str>(value)) return YAML::Node(value.cast<std::string>());
  if (py::isinstance<py::float_>(value)) return YAML::Node(FloatText(py::float_(value)));
  // int and numpy's integers (which are not int subclasses) both have __index__.
  if (py::hasattr(value, "__index__")) return YAML::Node(py::str(py::int_(value)).cast<std::string>());
  if (py::hasattr(value, "__float__")) return YAML::Node(FloatText(py::float_(value)));
  throw ConfigError(where + ": a value of type " + py::str(py::type::of(value).attr("__name__")).cast<std::string>() +
                    " is not a parameter value; expected a bool, number, string or list of them");
}

}  // namespace

YAML::Node ParamsFromPython(const py::handle& params, const std::string& where) {
  YAML::Node out(YAML::NodeType::Map);
  if (params.is_none()) return out;
  if (!py::isinstance<py::dict>(params)) {
    throw ConfigError(where + ": parameters must be a dict, got " +
                      py::str(py::type::of(params).attr("__name__")).cast<std::string>());
  }
  for (const auto& [key, value] : py::reinterpret_borrow<py::dict>(params)) {
    if (!py::isinstance<py::str>(key)) {
      throw ConfigError(where + ": parameter name " + py::repr(key).cast<std::string>() + " is not a string");
    }
    const std::string name = key.cast<std::string>();
    const std::string at = where + ", parameter '" + name + "'";
    if (py::isinstance<py::list>(value) || py::isinstance<py::tuple>(value) || py::isinstance<py::array>(value)) {
      YAML::Node list(YAML::NodeType::Sequence);
      for (const auto& element : value) list.push_back(ScalarFromPython(element, at));
      out[name] = list;
    } else {
      out[name] = ScalarFromPython(value, at);
    }
  }
  return out;
}

namespace {

py::object ValueToPython(const YAML::Node& node, ParamType type) {
  switch (type) {
    case ParamType::kBool: return py::bool_(node.as<bool>());
    case ParamType::kInt: return py::int_(node.as<int64_t>());
    case ParamType::kDouble: return py::float_(node.as<double>());
    case ParamType::kString: return py::str(node.as<std::string>());
    case ParamType::kDoubleList: return py::cast(node.as<std::vector<double>>());
    case ParamType::kIntList: return py::cast(node.as<std::vector<int64_t>>());
    case ParamType::kStringList: return py::cast(node.as<std::vector<std::string>>());
  }
  return py::none();
}

}  // namespace

py::dict ParamsToPython(const Params& params, const ParamSpecs& specs) {
  py::dict out;
  for (const auto& spec : specs) {
    if (params.Has(spec.name)) out[py::str(spec.name)] = ValueToPython(params.Yaml()[spec.name], spec.type);
  }
  return out;
}

py::array View(const py::dtype& dtype, std::vector<py::ssize_t> shape, const void* data, const py::handle& owner,
               bool writeable) {
  py::array array(dtype, std::move(shape), {}, data, owner);
  if (!writeable) py::detail::array_proxy(array.ptr())->flags &= ~py::detail::npy_api::NPY_ARRAY_WRITEABLE_;
  return array;
}

py::array BoolView(std::vector<py::ssize_t> shape, const uint8_t* data, const py::handle& owner, bool writeable) {
  static_assert(sizeof(bool) == sizeof(uint8_t));
  return View(py::dtype::of<bool>(), std::move(shape), data, owner, writeable);
}

void BindErrors(py::module_& m) {
  // The framework's error types, each also a subclass of the Python exception a caller would
  // catch for it: a bad value is a ValueError, an unknown component a LookupError, a bad file an
  // OSError (and a missing one a FileNotFoundError).
  auto make = [&m](const char* name, std::vector<py::handle> bases, const char* doc) {
    py::tuple base_tuple(bases.size());
    for (std::size_t i = 0; i < bases.size(); ++i) base_tuple[i] = py::reinterpret_borrow<py::object>(bases[i]);
    const std::string qualified = std::string("prefmarl.") + name;
    PyObject* type = PyErr_NewExceptionWithDoc(qualified.c_str(), doc, base_tuple.ptr(), nullptr);
    if (!type) throw py::error_already_set();
    m.attr(name) = py::reinterpret_steal<py::object>(type);
    return m.attr(name);
  };
  const py::object error = make("Error", {PyExc_Exception}, "Base of every error prefmarl raises on purpose.");
  const py::object config = make("ConfigError", {error, PyExc_ValueError},
                                 "A parameter, argument or value is wrong (the message names it).");
  const py::object plugin = make("PluginError", {error, PyExc_LookupError},
                                 "A component is unknown, or a plugin library did not load.");
  const py::object file = make("FileError", {error, PyExc_OSError},
                               "A data file is unreadable, truncated or foreign (the message names it).");
  const py::object missing = make("MissingFileError", {file, PyExc_FileNotFoundError}, "A file that is not there.");
  // The translator runs with the GIL held and the module alive, so the borrowed types stay valid.
  static PyObject *error_type = error.ptr(), *config_type = config.ptr(), *plugin_type = plugin.ptr(),
                  *file_type = file.ptr(), *missing_type = missing.ptr();
  py::register_exception_translator([](std::exception_ptr thrown) {
    try {
      if (thrown) std::rethrow_exception(thrown);
    } catch (const MissingFileError& e) {
      PyErr_SetString(missing_type, e.what());
    } catch (const ConfigError& e) {
      PyErr_SetString(config_type, e.what());
    } catch (const PluginError& e) {
      PyErr_SetString(plugin_type, e.what());
    } catch (const FileError& e) {
      PyErr_SetString(file_type, e.what());
    } catch (const Error& e) {
      PyErr_SetString(error_type, e.what());
    }
  });
}

namespace {

py::dict ComponentToPython(const ComponentInfo& info) {
  py::dict out;
  out["interface"] = info.interface_name;
  out["name"] = info.name;
  out["summary"] = info.summary;
  out["library"] = info.source;
  return out;
}

}  // namespace

void BindRegistry(py::module_& m) {
  m.attr("__version__") = VersionString();
  m.def(
      "plugins",
      []() {
        py::list out;
        for (const auto* info : LoadedRegistry().List()) out.append(ComponentToPython(*info));
        return out;
      },
      "Every registered component, as dicts with interface, name, summary and library (as `prefmarl plugins`).");
  m.def(
      "plugin_folders", []() { return LoadedRegistry().SearchedFolders(); },
      "The folders searched for plugin libraries, in order.");
  m.def(
      "plugin_failures", []() { return LoadedRegistry().LoadFailures(); },
      "One line per plugin library that did not load.");
  m.def(
      "interfaces", []() { return InterfaceNames(); }, "The interfaces components implement.");
  m.def(
      "describe",
      [](const std::string& interface_name, const std::string& name) {
        const ComponentInfo& info = LoadedRegistry().Find(interface_name, name);
        py::dict out = ComponentToPython(info);
        py::list parameters;
        for (const auto& p : info.params) {
          py::dict parameter;
          parameter["name"] = p.name;
          parameter["type"] = ToString(p.type);
          parameter["default"] = ValueToPython(p.default_value, p.type);
          parameter["doc"] = p.doc;
          parameter["constraint"] = p.ConstraintText();
          parameters.append(parameter);
        }
        out["parameters"] = parameters;
        return out;
      },
      py::arg("interface"), py::arg("name"),
      "A component's summary, library and declared parameters (as `prefmarl describe --json`).");
  m.def(
      "resolve_params",
      [](const std::string& interface_name, const std::string& name, const py::object& params) {
        const ComponentInfo& info = LoadedRegistry().Find(interface_name, name);
        const YAML::Node given = ParamsFromPython(params, interface_name + " '" + name + "'");
        // Creating the component runs its own cross-parameter checks too, as `prefmarl describe` does.
        const auto component = LoadedRegistry().CreateComponent(interface_name, name, given);
        return ParamsToPython(component->ResolvedParams(), info.params);
      },
      py::arg("interface"), py::arg("name"), py::arg("params") = py::none(),
      "The parameters a component would be created with from `params` (validated as the CLI does).");
  m.def("set_log_level", &SetLogLevel, py::arg("level"), "The framework's log level: trace, debug, info, warn, error, off.");
}

}  // namespace prefmarl::python

PYBIND11_MODULE(_prefmarl, m) {
  m.doc() = "prefmarl's framework from Python (docs/python.md); import the package `prefmarl`, not this module.";
  prefmarl::python::BindErrors(m);
  prefmarl::python::BindRegistry(m);
  prefmarl::python::BindEnvironment(m);
  prefmarl::python::BindEpisodes(m);
  prefmarl::python::BindModels(m);
}
