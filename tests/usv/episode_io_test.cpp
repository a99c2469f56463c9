// Episode dataset files: round trip, streaming to a temporary file, h5py as a user reads it, and
// the errors for missing, truncated and foreign files and bad indices.
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>

#include <gtest/gtest.h>

#include "prefmarl/core/episode_io.hpp"
#include "prefmarl/core/error.hpp"
#include "prefmarl/core/hdf5.hpp"
#include "prefmarl/core/policy.hpp"
#include "usv_test_util.hpp"
#include "usv_domain/schema.hpp"

namespace prefmarl::testing {
namespace {

namespace fs = std::filesystem;

std::string TempPath(const std::string& name) {
  const fs::path dir = fs::path(PREFMARL_BINARY_DIR) / "test_tmp" / "usv";
  fs::create_directories(dir);
  return (dir / name).string();
}

// Episodes 0..n-1 of the heuristic and random policies on a small batch, in id order.
std::vector<EpisodeRecord> Collect(int n, const std::string& policy_name, bool with_observations = true) {
  auto env = MakeUsv("{num_envs: 3}");
  std::map<int64_t, EpisodeRecord> done;
  env->SetRecorder([&](EpisodeRecord&& r) { done.emplace(r.id, std::move(r)); }, with_observations);
  env->Reset(21);
  auto policy = LoadedRegistry().Create<Policy>(policy_name);
  std::vector<int32_t> actions(3 * env->Spec().num_learning);
  while (done.size() < static_cast<std::size_t>(n) || done.begin()->first != 0 ||
         std::prev(done.end())->first < n - 1) {
    policy->Act(*env, false, actions);
    env->Step(actions);
  }
  std::vector<EpisodeRecord> out;
  for (auto& [id, r] : done) {
    if (id < n) out.push_back(std::move(r));
  }
  return out;
}

std::string Write(const std::string& name, const std::vector<EpisodeRecord>& records, bool with_observations = true) {
  const std::string path = TempPath(name);
  EpisodeFileHeader header = EpisodeFileHeader::ForRecord(records.at(0));
  header.with_observations = with_observations;
  EpisodeWriter writer(path, header);
  for (const auto& r : records) writer.Append(r);
  writer.Close();
  return path;
}

void ExpectEqualRecords(const EpisodeRecord& a, const EpisodeRecord& b) {
  EXPECT_EQ(a.id, b.id);
  EXPECT_EQ(a.seed, b.seed);
  EXPECT_EQ(a.length, b.length);
  EXPECT_EQ(a.outcome, b.outcome);
  EXPECT_EQ(a.num_learning, b.num_learning);
  EXPECT_EQ(a.num_agents, b.num_agents);
  EXPECT_EQ(a.obs_size, b.obs_size);
  EXPECT_EQ(a.x, b.x);
  EXPECT_EQ(a.y, b.y);
  EXPECT_EQ(a.state_fields, b.state_fields);
  EXPECT_EQ(a.field_values, b.field_values);
  EXPECT_EQ(a.alive, b.alive);
  EXPECT_EQ(a.observation, b.observation);
  EXPECT_EQ(a.action, b.action);
  EXPECT_EQ(a.reward, b.reward);
  EXPECT_EQ(a.pair_flags, b.pair_flags);
  EXPECT_EQ(a.flag_values, b.flag_values);
  EXPECT_EQ(a.environment, b.environment);
  EXPECT_EQ(a.params_yaml, b.params_yaml);
  EXPECT_EQ(a.event_kinds, b.event_kinds);
  ASSERT_EQ(a.events.size(), b.events.size());
  for (std::size_t i = 0; i < a.events.size(); ++i) {
    EXPECT_EQ(a.events[i].kind, b.events[i].kind);
    EXPECT_EQ(a.events[i].step, b.events[i].step);
    EXPECT_EQ(a.events[i].agent, b.events[i].agent);
    EXPECT_EQ(a.events[i].others, b.events[i].others);
    EXPECT_EQ(a.events[i].damaged_by, b.events[i].damaged_by);
  }
}

TEST(EpisodeFile, RoundTripGivesBackEveryRecord) {
  auto records = Collect(4, "random");
  auto heuristic = Collect(3, "heuristic");
  for (auto& r : heuristic) {
    r.id += 4;
    records.push_back(std::move(r));
  }
  const std::string path = Write("round_trip.h5", records);
  const EpisodeReader reader(path);
  ASSERT_EQ(reader.NumEpisodes(), 7);
  EXPECT_EQ(reader.Header().environment, "usv_pursuit");
  EXPECT_EQ(reader.Header().obs_size, 54);
  bool any_kill = false;
  for (int k = 0; k < 7; ++k) {
    SCOPED_TRACE("episode " + std::to_string(k));
    const EpisodeRecord r = reader.Read(k);
    ExpectEqualRecords(r, records[k]);
    EXPECT_EQ(reader.Lengths()[k], records[k].length);
    for (const auto& ev : r.events) any_kill |= r.KindName(ev) == "evader_killed" && !ev.damaged_by.empty();
  }
  EXPECT_TRUE(any_kill);  // the attacker lists made the trip too
}

TEST(EpisodeFile, WithoutObservationsTheRestRoundTrips) {
  const auto records = Collect(2, "random", /*with_observations=*/false);
  const EpisodeReader reader(Write("no_obs.h5", records, false));
  EXPECT_FALSE(reader.Header().with_observations);
  ExpectEqualRecords(reader.Read(1), records[1]);
  EXPECT_TRUE(reader.Read(1).observation.empty());
}

TEST(EpisodeFile, IsWrittenToATemporaryFileUntilClosed) {
  const std::string path = TempPath("streaming.h5");
  fs::remove(path);
  const auto records = Collect(1, "random");
  {
    auto env = MakeUsv();
    EpisodeWriter writer(path, EpisodeFileHeader::ForEnvironment(*env, true));
    writer.Append(records[0]);
    EXPECT_TRUE(fs::exists(path + ".tmp"));
    EXPECT_FALSE(fs::exists(path));
    writer.Close();
  }
  EXPECT_TRUE(fs::exists(path));
  EXPECT_FALSE(fs::exists(path + ".tmp"));
  {
    auto env = MakeUsv();
    EpisodeWriter abandoned(TempPath("abandoned.h5"), EpisodeFileHeader::ForEnvironment(*env, true));
    abandoned.Append(records[0]);
  }
  EXPECT_FALSE(fs::exists(TempPath("abandoned.h5")));
  EXPECT_FALSE(fs::exists(TempPath("abandoned.h5") + ".tmp"));
}

TEST(EpisodeFile, RecordsThatDoNotFitTheFileAreRefused) {
  auto records = Collect(1, "random");
  auto env = MakeUsv("{num_evaders: 4}");
  EpisodeWriter writer(TempPath("mismatch.h5"), EpisodeFileHeader::ForEnvironment(*env, true));
  try {
    writer.Append(records[0]);
    FAIL() << "a 5+5 episode went into a 5+4 file";
  } catch (const FileError& e) {
    EXPECT_NE(std::string(e.what()).find("mismatch.h5"), std::string::npos) << e.what();
  }
}

std::string ErrorOf(const std::string& path) {
  try {
    EpisodeReader reader(path);
  } catch (const FileError& e) {
    return e.what();
  }
  return "";
}

TEST(EpisodeFile, MissingTruncatedAndForeignFilesAreRefusedNamingTheFile) {
  const std::string missing = TempPath("does_not_exist.h5");
  EXPECT_NE(ErrorOf(missing).find(missing), std::string::npos);
  EXPECT_NE(ErrorOf(missing).find("no such file"), std::string::npos);

  const std::string text = TempPath("text.h5");
  std::ofstream(text) << "not hdf5\n";
  EXPECT_NE(ErrorOf(text).find("not an HDF5 file"), std::string::npos) << ErrorOf(text);

  const std::string good = Write("to_truncate.h5", Collect(2, "random"));
  const std::string truncated = TempPath("truncated.h5");
  fs::copy_file(good, truncated, fs::copy_options::overwrite_existing);
  fs::resize_file(truncated, fs::file_size(good) / 2);
  const std::string truncated_error = ErrorOf(truncated);
  EXPECT_NE(truncated_error.find(truncated), std::string::npos) << truncated_error;

  const std::string foreign = TempPath("foreign.h5");
  {
    h5::File f = h5::File::Create(foreign);
    const float values[3] = {1, 2, 3};
    f.Root().Write("weights", {3}, values);
    f.Commit();
  }
  const std::string foreign_error = ErrorOf(foreign);
  EXPECT_NE(foreign_error.find(foreign), std::string::npos);
  EXPECT_NE(foreign_error.find("not a prefmarl episode dataset"), std::string::npos) << foreign_error;
}

TEST(EpisodeFile, IndexOutOfRangeNamesTheNumberOfEpisodes) {
  const EpisodeReader reader(Write("index.h5", Collect(2, "random")));
  try {
    reader.Read(2);
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("has 2 episodes"), std::string::npos) << e.what();
  }
  EXPECT_THROW(reader.Read(-1), ConfigError);
}

// A file whose index was damaged (here by h5py) is refused when opened, naming the entry.
TEST(EpisodeFile, ACorruptIndexIsRefusedNamingTheEntry) {
  const auto records = Collect(3, "random", false);
  const std::string path = Write("corrupt.h5", records, false);
  const std::string script = TempPath("corrupt.py");
  std::ofstream(script) << "import sys, h5py\nwith h5py.File(sys.argv[1], 'r+') as f:\n"
                           "    f['index/length'][1] = -1\n";
  ASSERT_EQ(std::system(("/usr/bin/python3 " + script + " " + path).c_str()), 0);
  try {
    EpisodeReader reader(path);
    FAIL() << "a corrupt index was accepted";
  } catch (const FileError& e) {
    EXPECT_NE(std::string(e.what()).find(path + ": /index entry 1 (episode id 1): negative length -1"),
              std::string::npos)
        << e.what();
  }
}

// Files of versions 1 and 2 (made here by taking a version 3 file's declaration away with h5py:
// the datasets are the same) are refused with a pointer to the converter, and the one-line
// converter of docs/formats.md upgrades both to the same episodes and the same fingerprint.
TEST(EpisodeFile, EarlierVersionsAreRefusedUntilTheOneLineConverterUpgradesThem) {
  const auto records = Collect(3, "random", false);
  const std::string fingerprint = EpisodeReader(Write("version3.h5", records, false)).Fingerprint();
  const std::string python = "/usr/bin/python3 -c 'import h5py, sys; f = h5py.File(sys.argv[1], \"r+\"); ";
  for (const int version : {1, 2}) {
    const std::string path = Write("version" + std::to_string(version) + ".h5", records, false);
    const std::string downgrade = python + "del f.attrs[\"state_fields\"]; del f.attrs[\"pair_flags\"]; del f.attrs[\"fingerprint\"]; " +
                                  (version == 1 ? "del f.attrs[\"event_kinds\"]; " : "") + "f.attrs[\"version\"] = " +
                                  std::to_string(version) + "' " + path;
    ASSERT_EQ(std::system(downgrade.c_str()), 0);
    const std::string why = version == 1 ? "whose events are numbered without the names of their kinds"
                                         : "whose state fields and pair flags are not named in the file";
    EXPECT_NE(ErrorOf(path).find(path + ": episode format version " + std::to_string(version) + ", " + why +
                                 "; upgrade it to version 3 with the one-line converter of docs/formats.md "
                                 "(\"Files of earlier versions\")"),
              std::string::npos)
        << ErrorOf(path);
    // The converter exactly as docs/formats.md gives it.
    const std::string converter = python +
                                  "f.attrs[\"event_kinds\"] = \"evader_killed pursuer_killed island_collision boundary_exit arrival\"; "
                                  "f.attrs[\"state_fields\"] = \"theta:float32 v:float32 life:int32\"; "
                                  "f.attrs[\"pair_flags\"] = \"combat\"; f.attrs[\"version\"] = 3' " + path;
    ASSERT_EQ(std::system(converter.c_str()), 0);
    const EpisodeReader reader(path);
    ASSERT_EQ(reader.NumEpisodes(), 3);
    for (int k = 0; k < 3; ++k) ExpectEqualRecords(reader.Read(k), records[k]);
    EXPECT_EQ(reader.Fingerprint(), fingerprint) << "recomputed from the upgraded file's episodes";
  }
}

// A file crafted (here with h5py) to hold impossible values: refused where it is read, naming
// the file, the episode and the step.
TEST(EpisodeFile, RepeatedIdsNonFiniteStatesAndUnknownActionsAreRefused) {
  const auto records = Collect(3, "random", false);
  const auto env = MakeUsv("{num_envs: 3}");
  const std::string path = TempPath("crafted.h5");
  {
    EpisodeWriter writer(path, EpisodeFileHeader::ForEnvironment(*env, false));
    for (const auto& r : records) writer.Append(r);
    writer.Close();
  }
  const auto craft = [&](const std::string& name, const std::string& change) {
    const std::string copy = TempPath(name);
    fs::copy_file(path, copy, fs::copy_options::overwrite_existing);
    const std::string script = TempPath(name + ".py");
    std::ofstream(script) << "import sys, h5py\nwith h5py.File(sys.argv[1], 'r+') as f:\n    " << change << "\n";
    EXPECT_EQ(std::system(("/usr/bin/python3 " + script + " " + copy).c_str()), 0);
    return copy;
  };
  const std::string ids = craft("same_ids.h5", "f['index/id'][:] = 0");
  EXPECT_NE(ErrorOf(ids).find(ids + ": /index entry 1 (episode id 0): the id is also that of entry 0"), std::string::npos)
      << ErrorOf(ids);
  const auto read_error = [](const std::string& file, int64_t index) -> std::string {
    try {
      EpisodeReader(file).Read(index);
    } catch (const FileError& e) {
      return e.what();
    }
    return "accepted";
  };
  const std::string nan = craft("nan.h5", "f['states/x'][3, 1] = float('nan')");
  EXPECT_NE(read_error(nan, 0).find(nan + ": episode 0: state 3 (after step 3), agent 1: x is nan"), std::string::npos)
      << read_error(nan, 0);
  EXPECT_EQ(read_error(nan, 1), "accepted");
  const std::string inf = craft("inf.h5", "f['states/v'][f['index/state_offset'][2] + 1, 0] = float('inf')");
  EXPECT_NE(read_error(inf, 2).find(inf + ": episode 2: state 1 (after step 1), agent 0: v is inf"), std::string::npos)
      << read_error(inf, 2);
  const int actions = env->Spec().num_actions;
  const std::string action = craft("action.h5", "f['steps/action'][2, 4] = " + std::to_string(actions));
  EXPECT_NE(read_error(action, 0).find(action + ": episode 0: step 3, agent 4: action " + std::to_string(actions) +
                                       " is outside the action set (0.." + std::to_string(actions - 1)),
            std::string::npos)
      << read_error(action, 0);
  const std::string agent = craft("agent.h5", "f['events/agent'][0] = 99");
  std::string errors;  // the first event belongs to the first episode that has one
  for (int64_t k = 0; k < 3; ++k) errors += read_error(agent, k) + "\n";
  EXPECT_NE(errors.find("event at step"), std::string::npos) << errors;
  EXPECT_NE(errors.find("names agent 99; agents are 0.."), std::string::npos) << errors;
}

// The fingerprint names the episodes: stored by the writer, the same when recomputed from the
// episodes (as for a file from before fingerprints), different for other episodes.
TEST(EpisodeFile, TheFingerprintIdentifiesTheEpisodes) {
  const auto records = Collect(3, "random", false);
  const EpisodeReader reader(Write("fingerprint.h5", records, false));
  EpisodeFileHeader header = reader.Header();
  DatasetFingerprint recomputed(header);
  for (const auto& r : records) recomputed.Add(r);
  EXPECT_EQ(reader.Fingerprint(), recomputed.Hex());
  const EpisodeReader fewer(Write("fingerprint2.h5", {records[0], records[1]}, false));
  EXPECT_NE(fewer.Fingerprint(), reader.Fingerprint());
  const EpisodeReader other(Write("fingerprint3.h5", Collect(3, "heuristic", false), false));
  EXPECT_NE(other.Fingerprint(), reader.Fingerprint());
}

// As a user would: h5py opens the file and slices plain arrays with the index table.
TEST(EpisodeFile, H5pyReadsThePlainArrays) {
  const auto records = Collect(3, "heuristic");
  const std::string path = Write("h5py.h5", records);
  const std::string script = TempPath("read_episodes.py");
  std::ofstream(script) << R"(import sys, h5py, numpy as np
with h5py.File(sys.argv[1], "r") as f:
    assert f.attrs["format"] == "prefmarl.episodes", f.attrs["format"]
    assert f.attrs["environment"] == "usv_pursuit"
    assert f["params"].attrs["attack_range"] == 150.0
    idx = f["index"]
    n = len(idx["length"])
    assert f["states/x"].shape[0] == int(np.sum(idx["length"][:] + 1))
    assert f["steps/observation"].shape[1:] == (5, 54)
    for k in range(n):
        s0, t0, L = int(idx["state_offset"][k]), int(idx["step_offset"][k]), int(idx["length"][k])
        reward = f["steps/reward"][t0:t0 + L].sum()
        alive_end = int(f["states/alive"][s0 + L].sum())
        e0, ne = int(idx["event_offset"][k]), int(idx["event_count"][k])
        kills = int((f["events/type"][e0:e0 + ne] == f.attrs["event_kinds"].split().index("evader_killed")).sum())
        print(k, L, int(idx["outcome"][k]), "%.4f" % reward, alive_end, kills)
)";
  const std::string command = "/usr/bin/python3 " + script + " " + path;
  FILE* pipe = popen(command.c_str(), "r");
  ASSERT_NE(pipe, nullptr);
  std::string output;
  char buffer[256];
  while (fgets(buffer, sizeof(buffer), pipe)) output += buffer;
  ASSERT_EQ(pclose(pipe), 0) << command << "\n" << output;
  std::string expected;
  for (const auto& r : records) {
    double reward = 0;
    for (float value : r.reward) reward += value;
    int alive_end = 0, kills = 0;
    for (int a = 0; a < r.num_agents; ++a) alive_end += r.alive[r.StateIndex(r.length, a)];
    for (const auto& ev : r.events) kills += r.KindName(ev) == "evader_killed";
    char line[128];
    std::snprintf(line, sizeof(line), "%lld %d %d %.4f %d %d\n", static_cast<long long>(r.id), r.length,
                  static_cast<int>(r.outcome), reward, alive_end, kills);
    expected += line;
  }
  EXPECT_EQ(output, expected);
}

}  // namespace
}  // namespace prefmarl::testing
