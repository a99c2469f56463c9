// The Evaluator suite (conformance.hpp).
#include <string>
#include <vector>

#include "check_list.hpp"
#include "prefmarl/core/evaluator.hpp"
#include "prefmarl/core/label_io.hpp"

namespace prefmarl {

using conformance::Fail;
using conformance::Require;

std::vector<CheckResult> CheckEvaluator(const Registry& registry, const std::string& name,
                                        std::span<const EpisodeRecord> episodes) {
  conformance::CheckList checks;
  std::shared_ptr<Evaluator> evaluator;
  checks.Run("creates_with_defaults", [&] { evaluator = registry.Create<Evaluator>(name); });
  if (!evaluator) return checks.Take();

  // Evaluate() refuses a wrong number of labels and evidence outside the episode: its message
  // names both; this names the episode.
  std::vector<LabelRecord> records;
  checks.Run("valid_labels", [&] {
    for (const EpisodeRecord& episode : episodes) {
      try {
        records.push_back(evaluator->Evaluate(episode));
      } catch (const Error& e) {
        Fail("episode " + std::to_string(episode.id) + " (" + std::to_string(episode.num_learning) + " learning agents, " +
             std::to_string(episode.NumOthers()) + " others, " + std::to_string(episode.length) + " steps): " + e.what());
      }
    }
  });
  if (records.size() != episodes.size()) return checks.Take();

  checks.Run("poor_verdicts_have_evidence", [&] {
    for (const LabelRecord& record : records) {
      for (std::size_t i = 0; i < record.agents.size(); ++i) {
        if (record.agents[i].verdict == Verdict::kPoor && record.agents[i].evidence.empty()) {
          Fail("episode " + std::to_string(record.episode) + ", agent " + std::to_string(i) +
               ": a poor verdict without evidence");
        }
      }
    }
  });

  checks.Run("deterministic", [&] {
    for (std::size_t k = 0; k < episodes.size(); ++k) {
      Require(ToJsonLine(evaluator->Evaluate(episodes[k])) == ToJsonLine(records[k]),
              "episode " + std::to_string(episodes[k].id) + " labelled twice gave two records");
      Require(ToJsonLine(registry.Create<Evaluator>(name)->Evaluate(episodes[k])) == ToJsonLine(records[k]),
              "episode " + std::to_string(episodes[k].id) + ": a second evaluator object labels it otherwise");
    }
  });

  checks.Run("json_round_trip", [&] {
    for (const LabelRecord& record : records) {
      const std::string line = ToJsonLine(record);
      Require(ToJsonLine(ParseLabelLine(line, "evaluator '" + name + "'")) == line,
              "the record of episode " + std::to_string(record.episode) + " changes through JSON: " + line);
    }
  });

  checks.Run("refuses_inconsistent_records", [&] {
    Require(!episodes.empty(), "no episode to break");
    EpisodeRecord broken = episodes.back();
    broken.x.pop_back();
    conformance::RequireThrows<FileError>([&] { evaluator->Evaluate(broken); }, "a record with one x value short");
  });

  checks.Run("refuses_unknown_parameters", [&] { conformance::RequireUnknownParameterRefused<Evaluator>(registry, name); });

  checks.Run("valid_overlay", [&] { evaluator->Overlay(); });  // Overlay() validates its shapes

  // Margins() checks each value's count and its sign against the verdict; an evaluator that
  // measures none has nothing to check.
  if (evaluator->MeasuresMargins()) {
    checks.Run("margins_agree_with_verdicts", [&] {
      for (std::size_t k = 0; k < episodes.size(); ++k) {
        std::vector<double> margins;
        try {
          margins = evaluator->Margins(episodes[k]);
        } catch (const Error& e) {
          Fail(std::string("margins: ") + e.what());
        }
        Require(margins == registry.Create<Evaluator>(name)->Margins(episodes[k]),
                "episode " + std::to_string(episodes[k].id) + ": a second evaluator object measures other margins");
      }
    });
  }
  return checks.Take();
}

}  // namespace prefmarl
