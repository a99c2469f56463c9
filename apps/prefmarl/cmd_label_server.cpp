// `prefmarl label-server`: a person labels episodes in a browser (label_server/label_server.hpp);
// the labels are written as label records that import-labels and the pipeline read unchanged.
#include <fcntl.h>
#include <signal.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <memory>
#include <optional>
#include <thread>

#include "commands.hpp"
#include "label_server.hpp"
#include "prefmarl/core/error.hpp"
#include "prefmarl/core/plugin_loader.hpp"
#include "prefmarl/core/query_selector.hpp"
#include "prefmarl/reward/reward_model.hpp"
#include "prefmarl/reward/reward_training.hpp"
#include "prefmarl/stages/labeling.hpp"

namespace prefmarl::cli {
namespace {

struct LabelServerCommand {
  LabelServerOptions options;
  std::string criterion;
  std::string level = "agent";
  std::string suggest;
  std::string order = "file";
  std::string model;
  std::string selector;  // "" = disagreement
  uint64_t seed = 1;
  std::optional<int> refit_every;
  std::vector<std::string> overrides;
};

constexpr const char* kDefaultSelector = "disagreement";
// What --set names the refits' training options by: training.max_epochs=4.
constexpr const char* kTrainingKeys = "training";

// The serving order the options ask for: none (file order), or the model and selector of
// --order uncertainty, and its refits. `names` gets the selector (and "training" with
// --refit-every), so that --set may address them.
UncertaintyOrder OrderOf(const LabelServerCommand& c, std::vector<std::string>& names) {
  if (c.order != "file" && c.order != "uncertainty") {
    throw ConfigError("label-server: --order '" + c.order + "' is not one of file, uncertainty");
  }
  if (c.order == "file") {
    if (!c.model.empty() || !c.selector.empty() || c.refit_every) {
      throw ConfigError(std::string("label-server: ") +
                        (!c.model.empty() ? "--model" : !c.selector.empty() ? "--selector" : "--refit-every") +
                        " is read only with --order uncertainty");
    }
    return {};
  }
  if (c.model.empty()) {
    throw ConfigError("label-server: --order uncertainty needs --model, a reward-model file (.h5) of fit-reward "
                      "(an ensemble, --ensemble K, for the default selector disagreement)");
  }
  UncertaintyOrder order;
  order.model_path = c.model;
  order.seed = c.seed;
  const std::string selector = c.selector.empty() ? kDefaultSelector : c.selector;
  names.push_back(selector);
  if (c.refit_every) names.push_back(kTrainingKeys);
  if (c.refit_every) {
    if (*c.refit_every < 1) {
      throw ConfigError("label-server: --refit-every " + std::to_string(*c.refit_every) +
                        " is not a number of labels; expected at least 1 (without it the model is never refitted)");
    }
    order.refit_every = *c.refit_every;
    order.refit_training = std::make_shared<RewardTrainingOptions>(RewardTrainingOptionsFrom(Params::Resolve(
        RewardTrainingSpecs(), ParamsFromOverrides(kTrainingKeys, c.overrides, names), "label-server --set training")));
  }
  order.selector = LoadedRegistry().Create<QuerySelector>(selector, ParamsFromOverrides(selector, c.overrides, names));
  order.model = RewardModel::Load(c.model, LoadedRegistry());
  return order;
}

// Ctrl-C and SIGTERM write a byte here, whichever thread the kernel gives them to: a process-wide
// handler works whatever threads exist, where a signal mask does not reach the threads that
// libraries start before it is set (OpenBLAS's pool, started when the library loads).
int stop_pipe[2] = {-1, -1};

void OnStopSignal(int) {
  const int saved = errno;
  const char byte = 1;
  [[maybe_unused]] const ssize_t written = ::write(stop_pipe[1], &byte, 1);
  errno = saved;
}

void Serve(const LabelServerCommand& c) {
  LabelServerOptions options = c.options;
  options.level = FeedbackLevelFromString(c.level);
  std::vector<std::string> names = {c.criterion};
  if (!c.suggest.empty() && c.suggest != c.criterion) names.push_back(c.suggest);
  UncertaintyOrder order = OrderOf(c, names);
  const auto criterion = CreateEvaluator(LoadedRegistry(), c.criterion, c.overrides, names);
  const auto suggest = c.suggest.empty() ? nullptr
                       : c.suggest == c.criterion ? criterion
                                                  : CreateEvaluator(LoadedRegistry(), c.suggest, c.overrides, names);
  LabelServer server(options, criterion, suggest, std::move(order));
  server.Bind();

  if (::pipe2(stop_pipe, O_CLOEXEC) != 0) throw Error(std::string("label-server: cannot create a pipe: ") + std::strerror(errno));
  struct sigaction action = {};
  action.sa_handler = OnStopSignal;
  sigemptyset(&action.sa_mask);
  action.sa_flags = SA_RESTART;
  ::sigaction(SIGINT, &action, nullptr);
  ::sigaction(SIGTERM, &action, nullptr);
  std::thread stopper([&] {
    char byte = 0;
    while (::read(stop_pipe[0], &byte, 1) < 0 && errno == EINTR) {
    }
    server.Stop();
  });
  std::printf("label-server: serving %s (%s); Ctrl-C stops\n", server.Url().c_str(), server.Summary().c_str());
  std::fflush(stdout);
  server.Serve();
  // Serve() also returns when listening fails; wake the stopper so that it can be joined.
  OnStopSignal(0);
  stopper.join();
  std::printf("label-server: stopped (%s)\n", server.Summary().c_str());
}

const CommandRegistration kLabelServer("label-server", [](CLI::App& app, const GlobalOptions&) {
  auto* cmd = app.add_subcommand("label-server", "Label episodes in a browser: replay, click pursuers good/poor");
  auto c = std::make_shared<LabelServerCommand>();
  cmd->add_option("--episodes", c->options.episodes, "Episode file (.h5) written by rollout")->required();
  cmd->add_option("--criterion", c->criterion, "Criterion the labels judge (an evaluator name, e.g. in_circle)")
      ->required();
  cmd->add_option("--out", c->options.out, "Label file (.jsonl); appended to, and resumed from when it exists; locked while serving")
      ->required();
  cmd->add_option("--annotator", c->options.annotator, "Your name; records get source human:<name>")
      ->capture_default_str();
  cmd->add_option("--level", c->level, "agent (each pursuer good/poor) or team (which of two episodes)")
      ->capture_default_str();
  cmd->add_option("--bind", c->options.bind, "Address to listen on; a non-loopback one needs --token")
      ->capture_default_str();
  cmd->add_option("--port", c->options.port, "TCP port (0: any free port; one in use is refused)")->capture_default_str();
  cmd->add_option("--token", c->options.token, "Secret every request must carry (open the page at /?token=...)");
  cmd->add_option("--suggest", c->suggest, "Evaluator whose verdicts and evidence pre-fill the page (without it no verdict is pre-filled)");
  cmd->add_option("--order", c->order,
                  "file (the episode file's order) or uncertainty (first the episodes --model is least sure of, "
                  "as --selector ranks them; at team level the pairs it proposes)")
      ->capture_default_str();
  cmd->add_option("--model", c->model, "Reward-model file (.h5) of fit-reward that --order uncertainty ranks by; an ensemble "
                                       "(fit-reward --ensemble K) for the default selector");
  cmd->add_option("--selector", c->selector,
                  "Query selector that ranks the episodes for --order uncertainty: disagreement (the default), "
                  "entropy, kcenter, uniform");
  cmd->add_option("--refit-every", c->refit_every,
                  "With --order uncertainty: after every N labels, refit the model in the background on the labels "
                  "of --out (written beside it: labels.jsonl -> labels.model.h5) and rank what is left by it");
  cmd->add_option("--seed", c->seed, "Seed of the selector's ranking (its ties, uniform's draw) and of the refits")
      ->capture_default_str();
  cmd->add_option("--set", c->overrides,
                  "Parameter <component>.<parameter>=<value> of the criterion, the suggestion or the selector, or "
                  "training.<key>=<value> of the refits (fit-reward's training keys) (repeatable)")
      ->check(OverrideValidator());
  cmd->callback([c] { Serve(*c); });
});

}  // namespace
}  // namespace prefmarl::cli
