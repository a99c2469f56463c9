// `prefmarl label`, `evaluate` and `import-labels` end to end on a tiny heuristic dataset.
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <functional>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <unistd.h>

#include "support/process.hpp"

#include "prefmarl/core/episode_io.hpp"
#include "prefmarl/core/error.hpp"
#include "prefmarl/core/label_io.hpp"
#include "prefmarl/core/plugin_loader.hpp"
#include "prefmarl/core/registry.hpp"
#include "prefmarl/stages/labeling.hpp"
#include "prefmarl/stages/rollout.hpp"

namespace prefmarl {
namespace {

namespace fs = std::filesystem;

class LabelCliTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    // CTest runs every test in its own process, in parallel: each process gets its own folder.
    dir_ = fs::temp_directory_path() / ("prefmarl_label_cli_test_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    ASSERT_EQ(Run("rollout --policy heuristic --episodes 10 --seed 5 --no-observations --out " + Path("e.h5")), 0);
  }
  static void TearDownTestSuite() { fs::remove_all(dir_); }

  static std::string Path(const std::string& name) { return (dir_ / name).string(); }
  // Runs the CLI with `args`; Output() is what it printed.
  static int Run(const std::string& args) {
    last_ = testing::RunCli(args);
    return last_.exit_code;
  }
  static std::string Output() { return last_.output; }

  static fs::path dir_;
  static testing::CommandResult last_;
};

fs::path LabelCliTest::dir_;
testing::CommandResult LabelCliTest::last_;

TEST_F(LabelCliTest, LabelWritesOneRecordPerEpisodeAndEvaluatePrintsTheSameRate) {
  ASSERT_EQ(Run("label --episodes " + Path("e.h5") + " --evaluator assignment --out " + Path("a.jsonl")), 0) << Output();
  const std::string label_output = Output();
  const auto records = ReadLabelFile(Path("a.jsonl"));
  ASSERT_EQ(records.size(), 10u);
  EXPECT_EQ(records[3].episode, 3);
  EXPECT_EQ(records[3].criterion, "assignment");
  ASSERT_EQ(Run("evaluate --episodes " + Path("e.h5") + " --evaluator assignment --evaluator in_circle"), 0) << Output();
  const std::string rate = label_output.substr(label_output.find("satisfaction"), 24);
  EXPECT_NE(Output().find("assignment: " + rate), std::string::npos) << Output() << "\nvs\n" << label_output;
  EXPECT_NE(Output().find("in_circle: satisfaction"), std::string::npos);
  ASSERT_EQ(Run("evaluate --json --episodes " + Path("e.h5") + " --evaluator crossing --set crossing.crossing_window=3"),
            0);
  EXPECT_NE(Output().find("crossing_window: 3"), std::string::npos) << Output();
}

TEST_F(LabelCliTest, NoiseFlipsTrainingLabelsOnly) {
  ASSERT_EQ(Run("label --episodes " + Path("e.h5") + " --evaluator in_circle --out " + Path("clean.jsonl")), 0);
  ASSERT_EQ(Run("label --episodes " + Path("e.h5") + " --evaluator in_circle --noise 0.1 --seed 2 --out " +
                Path("noisy.jsonl")),
            0)
      << Output();
  // 8 training episodes x 5 pursuers: round(0.1 x 40) = 4 flips.
  EXPECT_NE(Output().find("flipped 4 agent labels of the 8 training episodes"), std::string::npos) << Output();
  const auto clean = ReadLabelFile(Path("clean.jsonl"));
  const auto noisy = ReadLabelFile(Path("noisy.jsonl"));
  int flipped = 0;
  for (std::size_t r = 0; r < clean.size(); ++r) {
    for (std::size_t a = 0; a < clean[r].agents.size(); ++a) flipped += clean[r].agents[a].verdict != noisy[r].agents[a].verdict;
  }
  EXPECT_EQ(flipped, 4);
  EXPECT_NE(Run("label --episodes " + Path("e.h5") + " --evaluator in_circle --noise 2 --out " + Path("x.jsonl")), 0);
  EXPECT_NE(Output().find("outside [0, 1]"), std::string::npos) << Output();
  EXPECT_NE(Run("label --episodes " + Path("e.h5") + " --evaluator in_circle --set crossing.crossing_window=3 --out " +
                Path("x.jsonl")),
            0);
  EXPECT_NE(Output().find("expected <evaluator>.<parameter>=<value>"), std::string::npos) << Output();
}

TEST_F(LabelCliTest, ATeacherAnswersForEachEvaluator) {
  ASSERT_EQ(Run("label --episodes " + Path("e.h5") + " --evaluator in_circle --out " + Path("teacher_truth.jsonl")), 0) << Output();
  const auto truth = ReadLabelFile(Path("teacher_truth.jsonl"));
  ASSERT_EQ(Run("label --episodes " + Path("e.h5") + " --evaluator in_circle --teacher oracle --out " + Path("teacher_oracle.jsonl")),
            0)
      << Output();
  EXPECT_NE(Output().find("in_circle: answered by teacher:oracle(): 0 episodes skipped"), std::string::npos) << Output();
  const auto oracle = ReadLabelFile(Path("teacher_oracle.jsonl"));
  ASSERT_EQ(oracle.size(), truth.size());
  for (std::size_t r = 0; r < truth.size(); ++r) {
    EXPECT_EQ(oracle[r].source, "teacher:oracle()");
    EXPECT_EQ(oracle[r].dataset, truth[r].dataset);
    for (std::size_t a = 0; a < truth[r].agents.size(); ++a) EXPECT_EQ(oracle[r].agents[a].verdict, truth[r].agents[a].verdict);
  }
  // A teacher who always errs, with its parameter set like an evaluator's.
  ASSERT_EQ(Run("label --episodes " + Path("e.h5") + " --evaluator in_circle --teacher mistake --set mistake.p=1 --seed 4 --out " +
                Path("teacher_mistake.jsonl")),
            0)
      << Output();
  const auto wrong = ReadLabelFile(Path("teacher_mistake.jsonl"));
  ASSERT_EQ(wrong.size(), truth.size());
  EXPECT_EQ(wrong[0].source.rfind("teacher:mistake(p=1", 0), 0u) << wrong[0].source;
  for (std::size_t r = 0; r < truth.size(); ++r) {
    for (std::size_t a = 0; a < truth[r].agents.size(); ++a) EXPECT_NE(wrong[r].agents[a].verdict, truth[r].agents[a].verdict);
  }
  // Skipped episodes have no record.
  ASSERT_EQ(Run("label --episodes " + Path("e.h5") + " --evaluator in_circle --teacher skip --set skip.q=1 --out " +
                Path("teacher_skip.jsonl")),
            0)
      << Output();
  EXPECT_NE(Output().find("10 episodes skipped (no record)"), std::string::npos) << Output();
  EXPECT_TRUE(ReadLabelFile(Path("teacher_skip.jsonl")).empty());
  // Refused in one line, nothing written.
  for (const auto& [args, message] : std::vector<std::pair<std::string, std::string>>{
           {"--teacher mistake --noise 0.1", "teacher 'mistake' and noise 0.1 are both given"},
           {"--teacher nope", "unknown teacher 'nope'"},
           {"--teacher in_circle", "teacher 'in_circle' has the name of an evaluator"},
           {"--teacher skip --set skip.q=2", "parameter 'q'"}}) {
    EXPECT_NE(Run("label --episodes " + Path("e.h5") + " --evaluator in_circle " + args + " --out " + Path("teacher_refused.jsonl")), 0);
    EXPECT_NE(Output().find(message), std::string::npos) << args << ": " << Output();
    EXPECT_FALSE(fs::exists(Path("teacher_refused.jsonl"))) << args;
  }
}

TEST_F(LabelCliTest, ImportIsAllOrNothing) {
  std::ofstream(Path("people.jsonl")) << R"({"episode": 1, "pursuer": 0, "verdict": "good"})" "\n"
                                      << R"({"episode": 1, "pursuer": 1, "verdict": "poor"})" "\n"
                                      << R"({"episode": 1, "pursuer": 2, "verdict": "good"})" "\n"
                                      << R"({"episode": 1, "pursuer": 3, "verdict": "good"})" "\n"
                                      << R"({"episode": 1, "pursuer": 4, "verdict": "poor"})" "\n";
  ASSERT_EQ(Run("import-labels --episodes " + Path("e.h5") + " --in " + Path("people.jsonl") +
                " --criterion crossing --source human:ann --out " + Path("imported.jsonl")),
            0)
      << Output();
  const auto imported = ReadLabelFile(Path("imported.jsonl"));
  ASSERT_EQ(imported.size(), 1u);
  ASSERT_EQ(Run("import-labels --episodes " + Path("e.h5") + " --in " + Path("people.jsonl") +
                " --criterion crossing --out " + Path("imported2.jsonl") + " --json"),
            0)
      << Output();
  const auto summary = nlohmann::json::parse(Output());
  EXPECT_EQ(summary["records"], 1);
  EXPECT_EQ(summary["episodes"], 10);
  EXPECT_EQ(summary["criterion"], "crossing");
  EXPECT_TRUE(summary.contains("satisfaction")) << Output();
  EXPECT_EQ(imported[0].source, "human:ann");
  EXPECT_DOUBLE_EQ(imported[0].TeamShare(), 0.6);

  std::ofstream(Path("bad.jsonl")) << R"({"episode": 1, "pursuer": 0, "verdict": "good"})" "\n"
                                   << R"({"episode": 10, "pursuer": 0, "verdict": "good"})" "\n";
  EXPECT_EQ(Run("import-labels --episodes " + Path("e.h5") + " --in " + Path("bad.jsonl") +
                " --criterion crossing --out " + Path("never.jsonl")),
            1);
  EXPECT_NE(Output().find(Path("bad.jsonl") + ":2: episode 10 is not in the dataset"), std::string::npos) << Output();
  EXPECT_FALSE(fs::exists(Path("never.jsonl")));
}

// A person's records keep their name through an import unless --source gives another.
TEST_F(LabelCliTest, ImportKeepsTheSourceOfARecordUnlessToldAnother) {
  ASSERT_EQ(Run("label --episodes " + Path("e.h5") + " --evaluator crossing --out " + Path("by_crossing.jsonl")), 0)
      << Output();
  std::vector<LabelRecord> records = ReadLabelFile(Path("by_crossing.jsonl"));
  for (auto& record : records) record.source = "human:ana";
  WriteLabelFile(Path("by_ana.jsonl"), records);
  ASSERT_EQ(Run("import-labels --episodes " + Path("e.h5") + " --in " + Path("by_ana.jsonl") +
                " --criterion crossing --out " + Path("kept.jsonl")),
            0)
      << Output();
  for (const auto& record : ReadLabelFile(Path("kept.jsonl"))) EXPECT_EQ(record.source, "human:ana");
  ASSERT_EQ(Run("import-labels --episodes " + Path("e.h5") + " --in " + Path("by_ana.jsonl") +
                " --criterion crossing --source human:bo --out " + Path("renamed.jsonl")),
            0)
      << Output();
  for (const auto& record : ReadLabelFile(Path("renamed.jsonl"))) EXPECT_EQ(record.source, "human:bo");
}

// Labels name the dataset they judge: made on one file, they are refused for another of the
// same shape (same number of episodes and pursuers), and accepted for their own.
TEST_F(LabelCliTest, LabelsOfAnotherDatasetOfTheSameShapeAreRefused) {
  ASSERT_EQ(Run("rollout --policy heuristic --episodes 10 --seed 6 --no-observations --out " + Path("other.h5")), 0);
  ASSERT_EQ(Run("label --episodes " + Path("e.h5") + " --evaluator crossing --out " + Path("own.jsonl")), 0) << Output();
  const std::string fingerprint = ReadLabelFile(Path("own.jsonl")).at(0).dataset;
  EXPECT_EQ(fingerprint.size(), 16u);
  EXPECT_EQ(Run("import-labels --episodes " + Path("other.h5") + " --in " + Path("own.jsonl") +
                " --criterion crossing --out " + Path("wrong.jsonl")),
            1);
  EXPECT_NE(Output().find(Path("own.jsonl") + ": the labels judge episode dataset " + fingerprint +
                          " (record of episode 0), but " + Path("other.h5") + " is dataset "),
            std::string::npos)
      << Output();
  EXPECT_FALSE(fs::exists(Path("wrong.jsonl")));
  ASSERT_EQ(Run("import-labels --episodes " + Path("e.h5") + " --in " + Path("own.jsonl") +
                " --criterion crossing --out " + Path("right.jsonl")),
            0)
      << Output();
  EXPECT_EQ(ReadLabelFile(Path("right.jsonl")).at(9).dataset, fingerprint);
  // A label file from before records named their dataset is imported, with a warning.
  {
    std::ifstream in(Path("own.jsonl"));
    std::ofstream out(Path("old.jsonl"));
    for (std::string line; std::getline(in, line);) {
      out << line.replace(line.find(",\"dataset\":\"" + fingerprint + "\""), 29, "") << "\n";
    }
  }
  ASSERT_EQ(Run("import-labels --episodes " + Path("other.h5") + " --in " + Path("old.jsonl") +
                " --criterion crossing --out " + Path("old_imported.jsonl")),
            0)
      << Output();
  EXPECT_NE(Output().find(Path("old.jsonl") + ":1: label records that name no episode dataset"), std::string::npos)
      << Output();
}

// A full disk (here a file size limit): label and import-labels name the file and the system's
// reason, exit 1, and leave neither the file nor its temporary.
TEST_F(LabelCliTest, AWriteThatFailsNamesTheFileAndTheReason) {
  ASSERT_EQ(Run("label --episodes " + Path("e.h5") + " --evaluator crossing --out " + Path("whole.jsonl")), 0) << Output();
  constexpr int kLimitKib = 1;
  ASSERT_GT(fs::file_size(Path("whole.jsonl")), kLimitKib * 1024u);
  for (const std::string& command : {"label --episodes " + Path("e.h5") + " --evaluator crossing --out " + Path("full.jsonl"),
                                    "import-labels --episodes " + Path("e.h5") + " --in " + Path("whole.jsonl") +
                                        " --criterion crossing --out " + Path("full.jsonl")}) {
    const testing::CommandResult r = testing::RunCliWithFileSizeLimit(command, kLimitKib);
    EXPECT_EQ(r.exit_code, 1) << command << "\n" << r.output;
    EXPECT_NE(r.output.find("prefmarl: error: " + Path("full.jsonl") + ": write failed: " + std::strerror(EFBIG)),
              std::string::npos)
        << command << "\n" << r.output;
    for (const auto& entry : fs::directory_iterator(dir_)) {
      EXPECT_NE(entry.path().filename().string().rfind("full.jsonl", 0), 0u) << entry.path();
    }
  }
}

// An output that is one of the command's inputs (by its name, another path or a link) is refused
// before anything is read or written, and the input stays as it was.
TEST_F(LabelCliTest, AnOutputThatIsAnInputIsRefused) {
  const std::string episodes = Path("e.h5");
  const auto size = fs::file_size(episodes);
  fs::create_symlink(episodes, Path("link.h5"));
  ASSERT_EQ(Run("label --episodes " + episodes + " --evaluator crossing --out " + Path("mine.jsonl")), 0);
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"label --episodes " + episodes + " --evaluator crossing --out " + episodes,
       "--out " + episodes + " is the same file as --episodes " + episodes},
      {"label --episodes " + Path("link.h5") + " --evaluator crossing --out " + episodes,
       "--out " + episodes + " is the same file as --episodes " + Path("link.h5")},
      {"render --episodes " + episodes + " --index 0 --out " + Path("./e.h5"),
       "--out " + Path("./e.h5") + " is the same file as --episodes " + episodes},
      {"import-labels --episodes " + episodes + " --in " + Path("mine.jsonl") + " --criterion crossing --out " +
           Path("mine.jsonl"),
       "--out " + Path("mine.jsonl") + " is the same file as --in " + Path("mine.jsonl")},
      {"import-labels --episodes " + episodes + " --in " + Path("mine.jsonl") + " --criterion crossing --out " +
           Path("link.h5"),
       "--out " + Path("link.h5") + " is the same file as --episodes " + episodes},
      {"rollout --policy heuristic --episodes 1 --seed 1 --out " + Path("mine.jsonl"),
       "--out " + Path("mine.jsonl") + " exists and is a label file, not an episode dataset"},
      {"render --episodes " + episodes + " --index 0 --out " + Path("mine.jsonl"),
       "--out " + Path("mine.jsonl") + " exists and is a label file, not an SVG figure"},
      {"label --episodes " + episodes + " --evaluator crossing --out " + Path("../" + dir_.filename().string() + "/link.h5"),
       "--out " + Path("../" + dir_.filename().string() + "/link.h5") + " is the same file as --episodes " + episodes}};
  for (const auto& [command, message] : cases) {
    EXPECT_EQ(Run(command), 1) << command;
    EXPECT_NE(Output().find("prefmarl: error: " + message), std::string::npos) << command << "\n" << Output();
  }
  EXPECT_EQ(fs::file_size(episodes), size);
  EXPECT_EQ(ReadLabelFile(Path("mine.jsonl")).size(), 10u);
  // A policy file is not replaced by the episodes played with it.
  fs::copy_file(std::string(PREFMARL_SOURCE_DIR) + "/models/base/policy.h5", Path("policy.h5"));
  EXPECT_EQ(Run("rollout --policy " + Path("policy.h5") + " --episodes 1 --seed 1 --out " + Path("policy.h5")), 1);
  EXPECT_NE(Output().find("--out " + Path("policy.h5") + " is the same file as --policy " + Path("policy.h5")),
            std::string::npos)
      << Output();
  EXPECT_EQ(Run("rollout --policy heuristic --episodes 1 --seed 1 --out " + Path("policy.h5")), 1);
  EXPECT_NE(Output().find("exists and is a model, not an episode dataset"), std::string::npos) << Output();
  // Replacing a file of the same kind is allowed, and said.
  ASSERT_EQ(Run("label --episodes " + episodes + " --evaluator in_circle --out " + Path("mine.jsonl")), 0) << Output();
  EXPECT_NE(Output().find("--out " + Path("mine.jsonl") + ": replacing the existing label file"), std::string::npos)
      << Output();
}

TEST_F(LabelCliTest, OneEpisodeGivesNoIntervalRatherThanNan) {
  ASSERT_EQ(Run("rollout --policy heuristic --episodes 1 --seed 5 --no-observations --out " + Path("one.h5")), 0);
  ASSERT_EQ(Run("evaluate --episodes " + Path("one.h5") + " --evaluator crossing"), 0) << Output();
  EXPECT_NE(Output().find("(no interval from 1 episode)"), std::string::npos) << Output();
  EXPECT_EQ(Output().find("nan"), std::string::npos) << Output();
}

// The labelling stage itself (what label, reproduce and the benchmarks call): one pass over the
// dataset, one file per criterion, each record naming the dataset, the counts in the summary.
TEST_F(LabelCliTest, TheLabellingStageWritesOneFilePerCriterion) {
  LabelingOptions options;
  options.episodes_path = Path("e.h5");
  options.evaluators = {"in_circle", "crossing"};
  options.overrides = {"in_circle.circle_radius=900"};
  options.out_paths = {Path("stage_in_circle.jsonl"), Path("stage_crossing.jsonl")};
  const LabelingSummary summary = LabelDatasetStage(options);
  const std::string fingerprint = EpisodeReader(Path("e.h5")).Fingerprint();
  EXPECT_EQ(summary.dataset, fingerprint);
  EXPECT_EQ(summary.episodes, 10);
  EXPECT_EQ(summary.train_episodes, 8u);
  ASSERT_EQ(summary.criteria.size(), 2u);
  for (std::size_t k = 0; k < 2; ++k) {
    const CriterionLabeling& c = summary.criteria[k];
    EXPECT_EQ(c.criterion, options.evaluators[k]);
    const auto records = ReadLabelFile(options.out_paths[k]);
    ASSERT_EQ(records.size(), 10u);
    EXPECT_EQ(c.records, 10u);
    std::size_t good = 0, agents = 0;
    for (const auto& r : records) {
      EXPECT_EQ(r.dataset, fingerprint);
      EXPECT_EQ(r.criterion, options.evaluators[k]);
      for (const auto& a : r.agents) good += a.verdict == Verdict::kGood;
      agents += r.agents.size();
    }
    EXPECT_EQ(c.clean.agents, agents);
    EXPECT_DOUBLE_EQ(c.GoodShare(), static_cast<double>(good) / static_cast<double>(agents));
  }
  EXPECT_EQ(summary.criteria[0].params["circle_radius"].as<double>(), 900.0);
  EXPECT_NE(summary.BriefReport().find("wrote " + options.out_paths[1] + " (10 records)"), std::string::npos)
      << summary.BriefReport();
  // The CLI with two evaluators writes the same files.
  ASSERT_EQ(Run("label --episodes " + Path("e.h5") + " --evaluator in_circle --evaluator crossing --set "
                "in_circle.circle_radius=900 --out " + Path("cli_in_circle.jsonl") + " --out " + Path("cli_crossing.jsonl")),
            0)
      << Output();
  for (const char* name : {"in_circle", "crossing"}) {
    std::ifstream a(Path(std::string("stage_") + name + ".jsonl")), b(Path(std::string("cli_") + name + ".jsonl"));
    std::stringstream ta, tb;
    ta << a.rdbuf();
    tb << b.rdbuf();
    EXPECT_EQ(ta.str(), tb.str()) << name;
  }
}

// A stage creates its components from the registry its options give, not from the plugins loaded.
TEST_F(LabelCliTest, TheLabelAndRolloutStagesUseTheRegistryTheyAreGiven) {
  Registry builtins;  // the random policy alone: no environment, no evaluator
  RegisterBuiltinComponents(builtins);
  const auto error_of = [](const std::function<void()>& stage) {
    try {
      stage();
    } catch (const std::exception& e) {
      return std::string(e.what());
    }
    return std::string("(no error)");
  };
  LabelingOptions labeling;
  labeling.episodes_path = Path("e.h5");
  labeling.evaluators = {"in_circle"};
  labeling.out_paths = {Path("given_registry.jsonl")};
  labeling.registry = &builtins;
  const std::string label_error = error_of([&] { LabelDatasetStage(labeling); });
  EXPECT_NE(label_error.find("unknown evaluator 'in_circle'"), std::string::npos) << label_error;
  EXPECT_FALSE(fs::exists(labeling.out_paths[0]));
  labeling.registry = nullptr;  // the plugins loaded have it
  EXPECT_EQ(LabelDatasetStage(labeling).criteria.at(0).records, 10u);

  RolloutOptions rollout;
  rollout.policy = "random";
  rollout.episodes = 2;
  rollout.seed = 1;
  rollout.out = Path("given_registry.h5");
  rollout.registry = &builtins;
  EXPECT_EQ(error_of([&] { RolloutStage(rollout); }), "no environment is registered (load a plugin that has one)");
  EXPECT_FALSE(fs::exists(rollout.out));
  rollout.registry = nullptr;
  EXPECT_EQ(RolloutStage(rollout).collect.episodes, 2);
  EXPECT_EQ(EpisodeReader(rollout.out).NumEpisodes(), 2);
}

TEST_F(LabelCliTest, BadLabellingOptionsAreRefusedAndNothingIsWritten) {
  const auto invalid = [](const std::function<void(LabelingOptions&)>& change) {
    LabelingOptions o;
    o.episodes_path = "e.h5";
    o.evaluators = {"in_circle"};
    o.out_paths = {"a.jsonl"};
    change(o);
    std::string error;
    EXPECT_FALSE(o.IsValid(&error));
    return error;
  };
  LabelingOptions fine;
  fine.episodes_path = "e.h5";
  fine.evaluators = {"in_circle"};
  fine.out_paths = {"a.jsonl"};
  EXPECT_TRUE(fine.IsValid(nullptr));
  EXPECT_EQ(invalid([](LabelingOptions& o) { o.evaluators.push_back("crossing"); }),
            "out_paths has 1 entries for 2 evaluators; expected one label file per evaluator");
  EXPECT_EQ(invalid([](LabelingOptions& o) {
              o.evaluators.push_back("in_circle");
              o.out_paths.push_back("b.jsonl");
            }),
            "evaluators names 'in_circle' twice; expected each evaluator once");
  EXPECT_EQ(invalid([](LabelingOptions& o) {
              o.evaluators.push_back("crossing");
              o.out_paths.push_back("a.jsonl");
            }),
            "out_paths names 'a.jsonl' twice; expected one label file per evaluator");
  EXPECT_EQ(invalid([](LabelingOptions& o) { o.evaluators.clear();
              o.out_paths.clear(); }),
            "evaluators is empty; expected at least one evaluator name");
  EXPECT_EQ(invalid([](LabelingOptions& o) { o.noise = -0.5; }), "noise -0.5 is outside [0, 1]");

  // An unknown evaluator among the names: the existing label file stays as it was.
  const std::string kept = Path("kept.jsonl");
  ASSERT_EQ(Run("label --episodes " + Path("e.h5") + " --evaluator crossing --out " + kept), 0) << Output();
  std::stringstream before;
  before << std::ifstream(kept).rdbuf();
  EXPECT_EQ(Run("label --episodes " + Path("e.h5") + " --evaluator crossing --evaluator nope --out " + kept + " --out " +
                Path("nope.jsonl")),
            1);
  EXPECT_NE(Output().find("nope"), std::string::npos) << Output();
  EXPECT_EQ(Run("label --episodes " + Path("e.h5") + " --evaluator crossing --evaluator in_circle --out " + kept), 1);
  EXPECT_NE(Output().find("labelling: out_paths has 1 entries for 2 evaluators"), std::string::npos) << Output();
  std::stringstream after;
  after << std::ifstream(kept).rdbuf();
  EXPECT_EQ(before.str(), after.str());
  EXPECT_FALSE(fs::exists(Path("nope.jsonl")));
}

}  // namespace
}  // namespace prefmarl
