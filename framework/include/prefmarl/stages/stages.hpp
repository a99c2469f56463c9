// Resumable stages, and how the ranks of a job share them: what `prefmarl reproduce` and
// `prefmarl sweep` are built on.
//
// A stage writes its output into its own folder and keeps a record, DIR/stages/<name>.json
// ('/' in the name becomes '.'): its key (a hash of its settings, StageKey) and whether it
// finished. A finished stage with the same key is skipped (unless its folder is gone: remove a
// stage's folder to have it run again); one with another key starts from scratch (its folder
// removed first); an interrupted one with the same key continues when it can
// (`continues`, and its folder holds a run: config.yaml, run.hpp; training continues from its
// newest checkpoint) and starts over otherwise.
//
// Independent stages (none reads another's output) go to free ranks: every rank walks the list of
// unfinished stages in order and takes the next one nobody has taken, by creating its claim file
// DIR/claims/<group>/<name> with O_CREAT | O_EXCL (atomic on a local disk, NFS v3 and later,
// Lustre, GPFS); so a rank that finishes early takes the next run instead of idling while another
// works through a long one. Rank 0 clears DIR/claims when the runner is made, so claims never
// outlive the job that made them: a rank that dies (which ends an mpirun job) leaves its stage
// claimed only until the next start, where its record, still unfinished, makes it run again. The
// claims need nothing but the shared folder the stages write anyway: no rank hands out work, so
// rank 0 runs stages like the others (a dispatching rank 0 would need a thread of its own making
// MPI calls, or would leave one of K ranks idle). One job per DIR at a time: rank 0 holds DIR's
// lock (FolderLock, run.hpp) for the runner's life, so a second job on DIR is refused naming the
// holder's pid before it touches anything.
#pragma once

#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "prefmarl/core/communicator.hpp"
#include "prefmarl/core/run.hpp"

namespace prefmarl {

// A key of a stage's settings: 16 hex digits of a stable hash of `text`.
std::string StageKey(std::string_view text);
// The JSON file at `path` (a stage's record or summary). FileError names the file when it cannot
// be opened or is not JSON.
nlohmann::ordered_json ReadJsonFile(const std::string& path);
// A stage name as one file name: '/' becomes '.' ("finetune/crossing_seed1" -> "finetune.crossing_seed1").
std::string Slug(std::string name);

struct Stage {
  std::string name;    // unique in DIR; may contain '/' ("finetune/crossing_seed1")
  std::string key;     // StageKey of its settings (and of the keys of the stages it reads)
  std::string folder;  // its output, removed before a fresh start ("" = none)
  // An interrupted stage with the same key continues (body(true)) when its folder holds a run
  // (config.yaml) instead of starting over (body(false) in an emptied folder).
  bool continues = false;
  std::function<void(bool resume)> body;
};

struct StageTiming {
  std::string stage;
  bool ran = false;      // false: finished earlier with the same key, skipped
  double seconds = 0.0;  // of the invocation that finished it (or that it failed in)
  int rank = -1;         // the rank that ran it in this invocation (-1: skipped)
  std::string error;     // StageErrors::kRecord: what it threw ("" = it finished)
};

// What a stage that throws does to the others: kStop rethrows (the stages after it read its
// output; under mpirun the job then ends); kRecord (independent runs of a sweep) writes the error
// into its record and StageTiming::error, leaves it unfinished (the next start runs it again), and
// goes on with the next stage.
enum class StageErrors { kStop, kRecord };

class StageRunner {
 public:
  // `dir`: the folder of the stages' records, which every rank sees, created (CreateOutputFolder:
  // FileError naming it when it cannot be) and locked by rank 0; `comm`: the ranks that share the
  // stages (not owned). `noun` names a stage in log lines ("stage X: running"). Every rank must
  // make the runner and call Run/RunIndependent in the same order.
  StageRunner(std::string dir, Communicator& comm, std::string noun = "stage");

  // Runs one stage unless it finished with `key`: on rank 0 while the others wait. Returns the
  // key, which downstream stages fold into theirs.
  std::string Run(const std::string& name, const std::string& key, const std::string& folder, bool continues,
                  const std::function<void(bool resume)>& body);

  // Runs the stages that did not finish with their key; none of them reads another's output.
  // Alone, in order; with K ranks, each rank takes the next unclaimed one when it is free (above),
  // and every rank returns once rank 0 holds every rank's timings. Rank 0 alone logs the skipped
  // ones; each rank logs the stages it ran.
  void RunIndependent(const std::vector<Stage>& stages, StageErrors errors = StageErrors::kStop);

  // Rank 0: every stage so far, in the order given; another rank: those it ran or found finished.
  const std::vector<StageTiming>& Timings() const { return timings_; }

 private:
  std::string RecordPath(const std::string& name) const;
  nlohmann::ordered_json Record(const std::string& name) const;
  // The seconds of the invocation that finished `stage` with its key; none when it did not.
  std::optional<double> Finished(const Stage& stage) const;
  StageTiming Execute(const Stage& stage, StageErrors errors);
  bool Claim(const std::string& claims, const Stage& stage) const;

  std::string dir_;
  Communicator& comm_;
  std::string noun_;
  std::optional<FolderLock> lock_;  // rank 0's
  int groups_ = 0;
  std::vector<StageTiming> timings_;
};

}  // namespace prefmarl
