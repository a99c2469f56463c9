// What the conformance suites share: running one named check, failing it with a reason, and the
// pieces several suites play with (a random-policy pass over an environment, temporary files).
#pragma once

#include <functional>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include "prefmarl/core/environment.hpp"
#include "prefmarl/core/policy.hpp"
#include "prefmarl/testing/conformance.hpp"

namespace prefmarl::conformance {

// A broken promise of the component under check; its message is the check's reason.
class CheckFailure : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

[[noreturn]] inline void Fail(const std::string& reason) { throw CheckFailure(reason); }
inline void Require(bool ok, const std::string& reason) {
  if (!ok) Fail(reason);
}

// Fails unless `body` throws an Error of type E; `what` says what should have been refused.
template <typename E, typename Body>
void RequireThrows(Body&& body, const std::string& what) {
  try {
    body();
  } catch (const E&) {
    return;
  }
  Fail(what + " was accepted");
}

// Fails unless creating `name` of `Interface` with an unknown parameter is refused by a ConfigError
// that names the key.
template <typename Interface>
void RequireUnknownParameterRefused(const Registry& registry, const std::string& name) {
  try {
    registry.Create<Interface>(name, YAML::Load("{no_such_parameter: 1}"));
  } catch (const ConfigError& e) {
    Require(std::string(e.what()).find("no_such_parameter") != std::string::npos,
            std::string("the refusal does not name the key: ") + e.what());
    return;
  }
  Fail("the unknown parameter 'no_such_parameter' was accepted");
}

// Collects the results of a suite's checks in order.
class CheckList {
 public:
  // Runs `body`; a CheckFailure or any other exception fails the check with its message.
  void Run(const std::string& name, const std::function<void()>& body);
  std::vector<CheckResult> Take() { return std::move(results_); }

 private:
  std::vector<CheckResult> results_;
};

// Plays `steps` steps of `env` with `policy` from Reset(seed); returns the finished records by id.
std::map<int64_t, EpisodeRecord> PlayRecorded(Environment& env, Policy& policy, uint64_t seed, int steps);

// A fresh path in the system's temporary folder for a file the check writes; `stem` names it.
class ScratchFile {
 public:
  explicit ScratchFile(const std::string& stem);
  ~ScratchFile();
  ScratchFile(const ScratchFile&) = delete;
  ScratchFile& operator=(const ScratchFile&) = delete;
  const std::string& Path() const { return path_; }

 private:
  std::string path_;
};

}  // namespace prefmarl::conformance
