// `prefmarl import-labels`: bring labels from a person or another tool into the pipeline, checked
// line by line against the dataset they belong to; nothing is written unless every line is valid.
#include <cstdio>
#include <iostream>
#include <memory>

#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "prefmarl/core/environment.hpp"
#include "prefmarl/core/error.hpp"
#include "prefmarl/core/feedback.hpp"
#include "prefmarl/core/label_io.hpp"
#include "prefmarl/core/output_file.hpp"
#include "prefmarl/core/plugin_loader.hpp"
#include "prefmarl/stages/labeling.hpp"

namespace prefmarl::cli {
namespace {

struct ImportCommand {
  std::string episodes;
  std::string in;
  std::string criterion;
  std::string source;  // "" = each label record's own, "import" for verdict lines
  std::string out;
  bool json = false;
};

void Import(const ImportCommand& c) {
  if (!c.source.empty() && c.source != "import" && (c.source.rfind("human:", 0) != 0 || c.source.size() == 6)) {
    throw ConfigError("--source '" + c.source + "': expected 'import' or 'human:<name>'");
  }
  CheckOutputFile(c.out, FileKind::kLabelFile, {{"--episodes", c.episodes}, {"--in", c.in}});
  const EpisodeReader reader(c.episodes);
  // A person's lines may name the agent with the word the pictures use (usv_pursuit: "pursuer"),
  // when the environment that played the dataset is at hand to say it.
  const EpisodeFileHeader& header = reader.Header();
  const Registry& registry = LoadedRegistry();
  const std::string noun = registry.Contains(Environment::kInterfaceName, header.environment)
                               ? RecordedStyle(registry, header.environment, header.params_yaml).learning_agent
                               : "";
  std::vector<LabelRecord> records = ImportLabels(c.in, LearningAgentsByEpisode(reader), c.criterion, c.source, noun);
  // Lines that name no dataset (a person's verdicts, an old label file) are taken as meant for
  // this one; ImportLabels warned about old label records.
  const DatasetMatch match = MatchLabelsToDataset(records, c.in, reader.Fingerprint(), c.episodes);
  if (match.status == DatasetMatch::Status::kMismatch) throw FileError(match.message);
  for (auto& record : records) record.dataset = reader.Fingerprint();
  WriteLabelFile(c.out, records);
  if (c.json) {
    nlohmann::ordered_json out = {{"out", c.out},           {"records", records.size()},
                                  {"episodes", reader.NumEpisodes()}, {"in", c.in},
                                  {"criterion", c.criterion}};
    if (!c.source.empty()) out["source"] = c.source;
    out["satisfaction"] = SummarizeSatisfaction(records).ToJson();
    std::cout << out.dump(2) << "\n";
    return;
  }
  std::printf("imported %zu episodes of %lld from %s: %s\nwrote %s\n", records.size(),
              static_cast<long long>(reader.NumEpisodes()), c.in.c_str(), SummarizeSatisfaction(records).BriefReport().c_str(),
              c.out.c_str());
}

const CommandRegistration kImport("import-labels", [](CLI::App& app, const GlobalOptions&) {
  auto* cmd = app.add_subcommand("import-labels", "Validate external labels against a dataset and write a label file");
  auto c = std::make_shared<ImportCommand>();
  cmd->add_option("--episodes", c->episodes, "Episode file (.h5) the labels belong to")->required();
  cmd->add_option("--in", c->in, "Labels: JSON Lines of label records or {episode, agent, verdict} lines (the environment's word for its agents, e.g. pursuer, for agent)")
      ->required();
  cmd->add_option("--criterion", c->criterion, "Criterion the labels judge, e.g. crossing")->required();
  cmd->add_option("--source", c->source,
                  "Who labelled, import or human:<name>, for every record (default: a label record's own source, "
                  "import for verdict lines)");
  cmd->add_option("--out", c->out, "Label file to write (.jsonl)")->required();
  cmd->add_flag("--json", c->json, "Print the summary as JSON");
  cmd->callback([c] { Import(*c); });
});

}  // namespace
}  // namespace prefmarl::cli
