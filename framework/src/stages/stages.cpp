#include "prefmarl/stages/stages.hpp"

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>

#include <fcntl.h>
#include <unistd.h>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "prefmarl/core/config.hpp"
#include "prefmarl/core/error.hpp"
#include "prefmarl/core/hash.hpp"
#include "prefmarl/core/logging.hpp"

namespace prefmarl {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using Json = nlohmann::ordered_json;

// Message tag of the stage timings the ranks send rank 0.
constexpr int kTimingsTag = 14;

double SecondsSince(Clock::time_point start) { return std::chrono::duration<double>(Clock::now() - start).count(); }

// The log files a stage adds (its run folder's log.txt) are dropped when it ends, so the next
// stage of the process does not write into them, and the log level it set (a run's log_level)
// is undone.
class LogScope {
 public:
  LogScope() : count_(Log().sinks().size()), level_(Log().level()) {}
  ~LogScope() {
    if (Log().sinks().size() > count_) Log().sinks().resize(count_);
    Log().set_level(level_);
  }
  LogScope(const LogScope&) = delete;
  LogScope& operator=(const LogScope&) = delete;

 private:
  std::size_t count_;
  spdlog::level::level_enum level_;
};

}  // namespace

nlohmann::ordered_json ReadJsonFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw FileError(path + ": cannot open");
  try {
    return nlohmann::ordered_json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    throw FileError(path + ": not JSON (" + std::string(e.what()) + ")");
  }
}

std::string Slug(std::string name) {
  std::replace(name.begin(), name.end(), '/', '.');
  return name;
}

std::string StageKey(std::string_view text) {
  Fnv1a64 hash;
  hash.Mix(text);
  return hash.Hex();
}

StageRunner::StageRunner(std::string dir, Communicator& comm, std::string noun)
    : dir_(std::move(dir)), comm_(comm), noun_(std::move(noun)) {
  if (comm_.Rank() == 0) {
    CreateOutputFolder(dir_);
    lock_.emplace(dir_);
    CreateOutputFolder(dir_ + "/stages");
    // Claims of an earlier job (one that was cut) mean nothing now.
    std::error_code ec;
    fs::remove_all(dir_ + "/claims", ec);
    if (ec) throw FileError(dir_ + "/claims: cannot remove the claims of an earlier job: " + ec.message());
  }
  comm_.Barrier();
}

std::string StageRunner::Run(const std::string& name, const std::string& key, const std::string& folder,
                             bool continues, const std::function<void(bool resume)>& body) {
  const Stage stage{name, key, folder, continues, body};
  const std::optional<double> finished = Finished(stage);
  comm_.Barrier();  // every rank has read the record before rank 0 rewrites it
  if (finished) {
    if (comm_.Rank() == 0) Log().info("{} {}: finished earlier, skipped", noun_, name);
    timings_.push_back({name, false, *finished, -1, ""});
  } else if (comm_.Rank() == 0) {
    timings_.push_back(Execute(stage, StageErrors::kStop));
  }
  comm_.Barrier();  // the others wait for rank 0's stage
  return key;
}

void StageRunner::RunIndependent(const std::vector<Stage>& stages, StageErrors errors) {
  const int rank = comm_.Rank(), size = comm_.Size();
  std::vector<const Stage*> pending;
  std::map<std::string, StageTiming> timings;
  for (const Stage& stage : stages) {
    if (const std::optional<double> finished = Finished(stage)) {
      if (rank == 0) Log().info("{} {}: finished earlier, skipped", noun_, stage.name);
      timings[stage.name] = {stage.name, false, *finished, -1, ""};
    } else {
      pending.push_back(&stage);
    }
  }
  const std::string claims = dir_ + "/claims/" + std::to_string(groups_++);
  if (size > 1 && rank == 0 && !pending.empty()) fs::create_directories(claims);
  comm_.Barrier();  // every rank has read the records (before any rank rewrites one), and claims/ exists
  Json mine = Json::array();
  for (const Stage* stage : pending) {
    if (size > 1 && !Claim(claims, *stage)) continue;  // another rank has it
    const StageTiming t = Execute(*stage, errors);
    timings[stage->name] = t;
    mine.push_back({{"stage", t.stage}, {"seconds", t.seconds}, {"error", t.error}});
  }
  if (size > 1 && !pending.empty()) {
    if (rank > 0) comm_.Send(0, kTimingsTag, mine.dump());
    if (rank == 0) {
      for (int from = 1; from < size; ++from) {
        for (const Json& t : Json::parse(comm_.Receive(from, kTimingsTag))) {
          const std::string name = t["stage"].get<std::string>();
          timings[name] = {name, true, t["seconds"].get<double>(), from, t["error"].get<std::string>()};
        }
      }
    }
  }
  for (const Stage& stage : stages) {
    if (const auto it = timings.find(stage.name); it != timings.end()) timings_.push_back(it->second);
  }
}

std::string StageRunner::RecordPath(const std::string& name) const { return dir_ + "/stages/" + Slug(name) + ".json"; }

Json StageRunner::Record(const std::string& name) const {
  const std::string path = RecordPath(name);
  return fs::exists(path) ? ReadJsonFile(path) : Json::object();
}

std::optional<double> StageRunner::Finished(const Stage& stage) const {
  const Json record = Record(stage.name);
  const bool done = record.value("key", "") == stage.key && record.value("done", false);
  // A finished stage whose folder was removed (by a person who wants it again) runs again.
  if (!done || (!stage.folder.empty() && !fs::exists(stage.folder))) return std::nullopt;
  return record.value("seconds", 0.0);
}

bool StageRunner::Claim(const std::string& claims, const Stage& stage) const {
  const std::string path = claims + "/" + Slug(stage.name);
  const int fd = ::open(path.c_str(), O_CREAT | O_EXCL | O_WRONLY | O_CLOEXEC, 0644);
  if (fd < 0) {
    if (errno == EEXIST) return false;
    throw FileError(path + ": cannot create the claim file: " + std::strerror(errno));
  }
  // Who holds it, for a person looking at a stuck job (no program reads it).
  char host[256] = "?";
  ::gethostname(host, sizeof(host) - 1);
  const std::string holder = fmt::format("rank={} size={} host={} pid={}\n", comm_.Rank(), comm_.Size(), host, ::getpid());
  const ssize_t written = ::write(fd, holder.data(), holder.size());
  ::close(fd);
  (void)written;
  return true;
}

StageTiming StageRunner::Execute(const Stage& stage, StageErrors errors) {
  const std::string record_path = RecordPath(stage.name);
  const Json record = Record(stage.name);
  const bool resume = record.value("key", "") == stage.key && stage.continues && !stage.folder.empty() &&
                      fs::is_regular_file(stage.folder + "/config.yaml");
  if (!resume && !stage.folder.empty()) fs::remove_all(stage.folder);
  const std::string where = comm_.Size() > 1 ? fmt::format(" on rank {} of {}", comm_.Rank(), comm_.Size()) : "";
  Log().info("{} {}: {}{}", noun_, stage.name, resume ? "continuing" : "running", where);
  WriteFileAtomically(record_path, Json{{"stage", stage.name}, {"key", stage.key}, {"done", false}}.dump(2) + "\n");
  const auto start = Clock::now();
  try {
    const LogScope log_scope;
    stage.body(resume);
  } catch (const std::exception& e) {
    if (errors == StageErrors::kStop) throw;
    const double seconds = SecondsSince(start);
    Log().error("{} {}: failed after {:.1f} s: {}", noun_, stage.name, seconds, e.what());
    WriteFileAtomically(record_path, Json{{"stage", stage.name},
                                          {"key", stage.key},
                                          {"done", false},
                                          {"seconds", seconds},
                                          {"error", e.what()}}
                                             .dump(2) +
                                         "\n");
    return {stage.name, true, seconds, comm_.Rank(), e.what()};
  }
  const double seconds = SecondsSince(start);
  WriteFileAtomically(record_path,
                      Json{{"stage", stage.name}, {"key", stage.key}, {"done", true}, {"seconds", seconds}}.dump(2) + "\n");
  Log().info("{} {}: finished in {:.1f} s{}", noun_, stage.name, seconds, where);
  return {stage.name, true, seconds, comm_.Rank(), ""};
}

}  // namespace prefmarl
