// Episode dataset files: a collection of EpisodeRecords in one HDF5 file, written while
// collecting and read back one episode at a time. Layout (plain arrays for h5py users) in
// docs/formats.md ("Episode datasets"):
//   /                 attributes format, version, environment, params (YAML), counts, fingerprint
//   /params           one attribute per environment parameter
//   /index/*          one row per episode: id, seed, length, outcome, offsets into the rest
//   /states/*         one row per state of every episode, [agents] wide: x, y, alive, each state field
//   /steps/*          one row per step of every episode, [learning agents](x obs / x others) wide:
//                     observation, action, reward, each pair flag
//   /events/*         one row per event; /events/members holds the attacker lists
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "prefmarl/core/episode.hpp"
#include "prefmarl/core/hash.hpp"

namespace prefmarl {

class Environment;

inline constexpr const char* kEpisodeFormatName = "prefmarl.episodes";
// 2: the root attribute `event_kinds` names the kinds `/events/type` numbers. 3: the root
// attributes `state_fields` and `pair_flags` name the environment's datasets in /states and
// /steps. docs/formats.md gives the one-line upgrade of version 1 and 2 files.
inline constexpr int kEpisodeFormatVersion = 3;

// What every episode of one file shares.
struct EpisodeFileHeader {
  std::string environment;  // component name
  std::string params_yaml;  // the environment's resolved parameters
  int num_learning = 0;
  int num_agents = 0;
  int obs_size = 0;
  int num_actions = 0;  // size of the action set (0: not recorded, files written before it was)
  bool with_observations = true;
  // The environment's declaration (EnvironmentSpec: state fields, pair flags, event kinds); every
  // record appended must declare the same lists.
  std::vector<StateFieldSpec> state_fields;
  std::vector<std::string> pair_flags;
  std::vector<std::string> event_kinds;

  static EpisodeFileHeader ForEnvironment(const Environment& env, bool with_observations);
  // The header of a file of episodes like `record` (with observations when it has them).
  static EpisodeFileHeader ForRecord(const EpisodeRecord& record);
};

// The identity of an episode dataset: 16 hex digits of a 64-bit FNV-1a hash of the environment,
// its parameters but the batch (num_envs, num_threads: how the games were stepped, never what they
// played) and every episode in file order (id, seed, length, outcome, every state and state
// field, action, reward, pair flag and event; not the observations, which follow from the states). Files with
// equal fingerprints hold the same episodes. Label records carry the fingerprint of
// the dataset they judge (labels.hpp), so labels are never applied to other episodes.
class DatasetFingerprint {
 public:
  explicit DatasetFingerprint(const EpisodeFileHeader& header);
  void Add(const EpisodeRecord& record);
  std::string Hex() const;

 private:
  Fnv1a64 hash_;
};

// Streams episodes into `path`: the file is written as `path`.tmp and moved into place by
// Close(), so an interrupted collection never leaves a half-written file under the final name.
// Close() stores the dataset's fingerprint (root attribute `fingerprint`).
// Each Append() extends the chunked, compressed datasets; nothing is held back in memory.
class EpisodeWriter {
 public:
  EpisodeWriter(const std::string& path, EpisodeFileHeader header);
  ~EpisodeWriter();
  EpisodeWriter(const EpisodeWriter&) = delete;
  EpisodeWriter& operator=(const EpisodeWriter&) = delete;

  // Validates `record` and checks it matches the header (agent counts, observations, actions
  // inside the action set), then appends it. Throws FileError naming the file and the mismatch.
  void Append(const EpisodeRecord& record);
  // Writes the episode count and moves the file into place. Without Close() the file is dropped.
  void Close();
  int64_t NumEpisodes() const { return num_episodes_; }

 private:
  struct State;
  std::unique_ptr<State> state_;
  EpisodeFileHeader header_;
  std::string path_;
  DatasetFingerprint fingerprint_;
  int64_t num_episodes_ = 0, num_states_ = 0, num_steps_ = 0, num_events_ = 0, num_members_ = 0;
};

// Reads an episode file. Opening checks the layout: a missing, truncated or foreign file, and
// two episodes with one id, give one FileError naming the file and what is wrong. Read() refuses
// an episode whose values are impossible (EpisodeRecord::Validate: non-finite positions, actions
// outside the action set, agent indices out of range), naming the file, episode and step.
class EpisodeReader {
 public:
  explicit EpisodeReader(const std::string& path);
  ~EpisodeReader();
  EpisodeReader(EpisodeReader&&) noexcept;

  int64_t NumEpisodes() const { return static_cast<int64_t>(length_.size()); }
  const EpisodeFileHeader& Header() const { return header_; }
  // Episode `index` (0-based) as a validated record. An index out of range throws ConfigError
  // naming the number of episodes.
  EpisodeRecord Read(int64_t index) const;
  // Lengths and outcomes of every episode (from the index table, no episode data read).
  const std::vector<int32_t>& Lengths() const { return length_; }
  const std::vector<int8_t>& Outcomes() const { return outcome_; }
  // The dataset's fingerprint (DatasetFingerprint): stored by the writer; for a file written
  // before fingerprints existed, computed from its episodes on the first call (reads them all).
  const std::string& Fingerprint() const;
  const std::string& Path() const { return path_; }

 private:
  struct State;
  std::unique_ptr<State> state_;
  std::string path_;
  EpisodeFileHeader header_;
  std::vector<int64_t> id_, state_offset_, step_offset_, event_offset_;
  std::vector<uint64_t> seed_;
  std::vector<int32_t> length_, event_count_;
  std::vector<int8_t> outcome_;
  mutable std::string fingerprint_;
};

}  // namespace prefmarl
