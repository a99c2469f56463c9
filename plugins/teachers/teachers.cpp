// The simulated teachers (teacher.hpp, docs/feedback_efficiency.md "Simulated teachers"): the
// attached evaluator's verdicts as they are (oracle), with mistakes, with skipped queries, with
// "about the same" for close teams, judged on the last steps only, a mix of annotators, and
// verdicts drawn with a probability that follows the evaluator's margin.
#include <algorithm>
#include <cmath>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "prefmarl/core/plugin.hpp"
#include "prefmarl/core/teacher.hpp"

namespace prefmarl {
namespace {

AgentAnswer Answered(LabelRecord record, std::string source = "") {
  record.source = std::move(source);  // the evaluator's name until here; the teacher's from now
  return {true, std::move(record)};
}

// Flips each verdict with probability p, marking a flipped one as FlipAgentLabels does.
void FlipVerdicts(std::vector<AgentLabel>& labels, double p, Rng& rng) {
  for (AgentLabel& label : labels) {
    if (!(rng.Uniform() < p)) continue;
    label.verdict = label.verdict == Verdict::kGood ? Verdict::kPoor : Verdict::kGood;
    Evidence flip;
    flip.kind = "noise_flip";
    label.evidence.push_back(flip);
  }
}

// Swaps a preference with probability p; "about the same" and skips stay as they are.
void SwapPreference(TeamAnswer& answer, double p, Rng& rng) {
  if (answer.kind == TeamAnswer::Kind::kPreference && rng.Uniform() < p) {
    std::swap(answer.record.better, answer.record.worse);
  }
}

ParamSpec ProbabilitySpec(const std::string& name, double value, const std::string& doc) {
  return ParamSpec::Double(name, value, doc).Range(0.0, 1.0);
}

class Oracle final : public Teacher {
 protected:
  AgentAnswer DoLabelEpisode(const EpisodeRecord& episode, Rng&) const override {
    return Answered(Truth().Evaluate(episode));
  }
  TeamAnswer DoCompareTeams(const EpisodeRecord& first, const EpisodeRecord& second, Rng&) const override {
    return CompareTeamShares(Truth().Evaluate(first), Truth().Evaluate(second));
  }
};

class Mistake final : public Teacher {
 public:
  explicit Mistake(const Params& params) : p_(params.GetDouble("p")) {}
  static ParamSpecs Declare() {
    return {ProbabilitySpec("p", 0.1, "probability that a verdict is flipped, or a team preference swapped")};
  }

 protected:
  AgentAnswer DoLabelEpisode(const EpisodeRecord& episode, Rng& rng) const override {
    LabelRecord record = Truth().Evaluate(episode);
    FlipVerdicts(record.agents, p_, rng);
    return Answered(std::move(record));
  }
  TeamAnswer DoCompareTeams(const EpisodeRecord& first, const EpisodeRecord& second, Rng& rng) const override {
    TeamAnswer answer = CompareTeamShares(Truth().Evaluate(first), Truth().Evaluate(second));
    SwapPreference(answer, p_, rng);
    return answer;
  }

 private:
  double p_;
};

class Skip final : public Teacher {
 public:
  explicit Skip(const Params& params) : q_(params.GetDouble("q")) {}
  static ParamSpecs Declare() { return {ProbabilitySpec("q", 0.1, "probability that a query goes unanswered")}; }

 protected:
  AgentAnswer DoLabelEpisode(const EpisodeRecord& episode, Rng& rng) const override {
    if (rng.Uniform() < q_) return {};
    return Answered(Truth().Evaluate(episode));
  }
  TeamAnswer DoCompareTeams(const EpisodeRecord& first, const EpisodeRecord& second, Rng& rng) const override {
    if (rng.Uniform() < q_) return {};
    return CompareTeamShares(Truth().Evaluate(first), Truth().Evaluate(second));
  }

 private:
  double q_;
};

class Equal final : public Teacher {
 public:
  explicit Equal(const Params& params) : margin_(params.GetDouble("margin")) {}
  static ParamSpecs Declare() {
    return {ParamSpec::Double("margin", 0.2, "team level: teams whose good shares differ by at most this are "
                                             "\"about the same\" (0.2 = one pursuer in five)")
                .Range(0.0, 1.0)};
  }

 protected:
  AgentAnswer DoLabelEpisode(const EpisodeRecord& episode, Rng&) const override {
    return Answered(Truth().Evaluate(episode));
  }
  TeamAnswer DoCompareTeams(const EpisodeRecord& first, const EpisodeRecord& second, Rng&) const override {
    return CompareTeamShares(Truth().Evaluate(first), Truth().Evaluate(second), margin_);
  }

 private:
  double margin_;
};

class Myopic final : public Teacher {
 public:
  explicit Myopic(const Params& params) : steps_(static_cast<int>(params.GetInt("steps"))) {}
  static ParamSpecs Declare() {
    return {ParamSpec::Int("steps", 50, "the evaluator judges only the last this many steps of each episode")
                .Positive()};
  }

 protected:
  AgentAnswer DoLabelEpisode(const EpisodeRecord& episode, Rng&) const override {
    return Answered(JudgeWindow(episode));
  }
  TeamAnswer DoCompareTeams(const EpisodeRecord& first, const EpisodeRecord& second, Rng&) const override {
    return CompareTeamShares(JudgeWindow(first), JudgeWindow(second));
  }

 private:
  // The verdicts on the window, their evidence pointing back into the whole episode.
  LabelRecord JudgeWindow(const EpisodeRecord& episode) const {
    LabelRecord record = Truth().Evaluate(LastSteps(episode, steps_));
    const int offset = std::max(episode.length - steps_, 0);
    for (AgentLabel& label : record.agents) {
      for (Evidence& evidence : label.evidence) {
        for (int32_t* step : {&evidence.step, &evidence.other_step}) {
          if (*step >= 0) *step += offset;
        }
      }
    }
    return record;
  }
  int steps_;
};

class Mix final : public Teacher {
 public:
  explicit Mix(const Params& params) : error_rates_(params.GetDoubles("error_rates")) {}
  static ParamSpecs Declare() {
    return {ParamSpec::DoubleList("error_rates", {0.0, 0.1, 0.3},
                                  "one annotator per entry, each with this probability of flipping a verdict or "
                                  "swapping a preference; each query goes to one of them, drawn uniformly")
                .Range(0.0, 1.0)};
  }

 protected:
  AgentAnswer DoLabelEpisode(const EpisodeRecord& episode, Rng& rng) const override {
    const std::size_t annotator = Draw(rng);
    LabelRecord record = Truth().Evaluate(episode);
    FlipVerdicts(record.agents, error_rates_[annotator], rng);
    return Answered(std::move(record), Source(annotator));
  }
  TeamAnswer DoCompareTeams(const EpisodeRecord& first, const EpisodeRecord& second, Rng& rng) const override {
    const std::size_t annotator = Draw(rng);
    TeamAnswer answer = CompareTeamShares(Truth().Evaluate(first), Truth().Evaluate(second));
    SwapPreference(answer, error_rates_[annotator], rng);
    answer.record.source = Source(annotator);
    return answer;
  }

 private:
  std::size_t Draw(Rng& rng) const { return rng.Below(static_cast<uint32_t>(error_rates_.size())); }
  // "teacher:mix(annotator=1,p=0.1)": the records say which annotator answered.
  std::string Source(std::size_t annotator) const {
    return "teacher:" + ComponentName() + "(annotator=" + std::to_string(annotator) +
           ",p=" + ResolvedParams().Yaml()["error_rates"][annotator].Scalar() + ")";
  }
  std::vector<double> error_rates_;
};

// Each verdict drawn with Bradley-Terry probability on the evaluator's margin (Evaluator::Margins):
// good with probability 1 / (1 + exp(-beta * margin)), so borderline agents are misjudged about
// half the time and clear ones almost never, as a person judging by eye would.
class Stochastic final : public Teacher {
 public:
  explicit Stochastic(const Params& params) : beta_(params.GetDouble("beta")) {}
  static ParamSpecs Declare() {
    return {ParamSpec::Double("beta", 0.1,
                              "rationality per unit of the evaluator's margin (metres for in_circle and crossing): "
                              "a verdict is good with probability 1 / (1 + exp(-beta * margin))")
                .Positive()};
  }

 protected:
  AgentAnswer DoLabelEpisode(const EpisodeRecord& episode, Rng& rng) const override {
    return Answered(Judge(episode, rng));
  }
  TeamAnswer DoCompareTeams(const EpisodeRecord& first, const EpisodeRecord& second, Rng& rng) const override {
    const LabelRecord judged_first = Judge(first, rng);
    return CompareTeamShares(judged_first, Judge(second, rng));
  }
  std::string DoRefusal(const Evaluator& evaluator) const override {
    if (evaluator.MeasuresMargins()) return "";
    return "evaluator '" + evaluator.ComponentName() +
           "' measures no margins (how far inside or outside its rule an agent was), which this teacher answers "
           "from; choose one that does (docs/feedback_efficiency.md, \"Simulated teachers\")";
  }

 private:
  // The evaluator's verdicts, each redrawn from its margin; one that changed gets evidence
  // "noise_flip" whose value is the margin.
  LabelRecord Judge(const EpisodeRecord& episode, Rng& rng) const {
    LabelRecord record = Truth().Evaluate(episode);
    const std::vector<double> margins = Truth().Margins(episode);
    for (std::size_t i = 0; i < record.agents.size(); ++i) {
      const double good_probability = 1.0 / (1.0 + std::exp(-beta_ * margins[i]));  // 0 and 1 at -/+infinity
      const Verdict drawn = rng.Uniform() < good_probability ? Verdict::kGood : Verdict::kPoor;
      AgentLabel& label = record.agents[i];
      if (drawn == label.verdict) continue;
      label.verdict = drawn;
      Evidence flip;
      flip.kind = "noise_flip";
      flip.value = margins[i];
      label.evidence.push_back(flip);
    }
    return record;
  }
  double beta_;
};

}  // namespace
}  // namespace prefmarl

PREFMARL_PLUGIN("teachers") {
  using prefmarl::Teacher;
  using prefmarl::Params;
  registrar.Add<Teacher>("oracle", "The evaluator's verdicts as they are", {},
                         [](const Params&) { return std::make_unique<prefmarl::Oracle>(); });
  registrar.Add<Teacher>("mistake", "Each verdict flipped (each team preference swapped) with probability p",
                         prefmarl::Mistake::Declare(),
                         [](const Params& p) { return std::make_unique<prefmarl::Mistake>(p); });
  registrar.Add<Teacher>("skip", "A fraction q of the queries unanswered", prefmarl::Skip::Declare(),
                         [](const Params& p) { return std::make_unique<prefmarl::Skip>(p); });
  registrar.Add<Teacher>("equal", "Team level: \"about the same\" when the good shares differ by at most margin",
                         prefmarl::Equal::Declare(),
                         [](const Params& p) { return std::make_unique<prefmarl::Equal>(p); });
  registrar.Add<Teacher>("myopic", "The evaluator judges only the last `steps` steps of each episode",
                         prefmarl::Myopic::Declare(),
                         [](const Params& p) { return std::make_unique<prefmarl::Myopic>(p); });
  registrar.Add<Teacher>("mix", "Several annotators with their own error rates, one drawn per query",
                         prefmarl::Mix::Declare(), [](const Params& p) { return std::make_unique<prefmarl::Mix>(p); });
  registrar.Add<Teacher>("stochastic",
                         "Each verdict good with probability sigmoid(beta * margin), on an evaluator that measures margins",
                         prefmarl::Stochastic::Declare(),
                         [](const Params& p) { return std::make_unique<prefmarl::Stochastic>(p); });
}
