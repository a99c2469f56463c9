// What the parts of the module _prefmarl share: the conversions between Python objects and the
// framework's parameter mappings, numpy views of buffers the framework owns, and the errors.
#pragma once

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <memory>
#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "prefmarl/core/environment.hpp"
#include "prefmarl/core/error.hpp"
#include "prefmarl/core/params.hpp"

namespace prefmarl::python {

namespace py = pybind11;

// A FileError about a path that is not there: raised in Python as prefmarl.MissingFileError,
// which is a FileNotFoundError too.
class MissingFileError : public FileError {
 public:
  using FileError::FileError;
};

bool PathExists(const std::string& path);

// Runs `read` on a file; a FileError it throws while `path` does not exist becomes a
// MissingFileError with the same message.
template <typename Read>
auto ReadingFile(const std::string& path, Read&& read) -> decltype(read()) {
  try {
    return read();
  } catch (const MissingFileError&) {
    throw;
  } catch (const FileError& e) {
    if (!PathExists(path)) throw MissingFileError(e.what());
    throw;
  }
}

// A Python dict of parameters (None: none) as the YAML mapping the registry resolves; `where`
// names it in messages. Values: bool, int, float, str, and lists of them.
YAML::Node ParamsFromPython(const py::handle& params, const std::string& where);
// Resolved parameters as a dict of Python values, typed by their declarations.
py::dict ParamsToPython(const Params& params, const ParamSpecs& specs);

// A numpy array of `shape` over `data`, which `owner` keeps alive; read-only unless `writeable`.
// No copy: the array views the memory.
py::array View(const py::dtype& dtype, std::vector<py::ssize_t> shape, const void* data, const py::handle& owner,
               bool writeable = false);
template <typename T>
py::array View(std::vector<py::ssize_t> shape, const T* data, const py::handle& owner, bool writeable = false) {
  return View(py::dtype::of<T>(), std::move(shape), data, owner, writeable);
}
// uint8 flags (0/1) viewed as numpy bools, which have the same one-byte layout.
py::array BoolView(std::vector<py::ssize_t> shape, const uint8_t* data, const py::handle& owner, bool writeable = false);

// An episode record as Python holds it, with the fingerprint of the file it was read from
// (empty otherwise), which the labels made of it carry.
struct PyEpisode {
  EpisodeRecord record;
  std::string dataset;
};

// The batched environment as Python holds it (env.cpp).
struct PyEnvironment {
  std::shared_ptr<Environment> env;
  uint64_t seed = 0;
  bool reset_done = false;
  // [env][agent]: the last step's final transitions, split by cause, for Gymnasium's
  // terminated / truncated; written by every step into these fixed buffers.
  std::vector<uint8_t> terminations, truncations;
  // Actions of another integer type than int32, converted here.
  std::vector<int32_t> converted_actions;
  // Episodes finished while recording, oldest first.
  std::vector<EpisodeRecord> finished;
  // The actions applied on the last step, for a reward model's Observe().
  std::vector<int32_t> last_actions;
};

// The actions of a Python array for `env`: its int32 data when it is a C-contiguous int32 array,
// else converted into `env.converted_actions`. ConfigError naming the problem for another shape or
// a non-integer dtype.
std::span<const int32_t> ActionsFromPython(PyEnvironment& env, const py::array& actions);

void BindErrors(py::module_& m);
void BindRegistry(py::module_& m);
void BindEnvironment(py::module_& m);
void BindEpisodes(py::module_& m);
void BindModels(py::module_& m);

}  // namespace prefmarl::python
