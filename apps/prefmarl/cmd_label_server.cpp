// `prefmarl label-server`: a person labels episodes in a browser (label_server/label_server.hpp);
// the labels are written as label records that import-labels and the pipeline read unchanged.
#include <pthread.h>
#include <signal.h>

#include <cstdio>
#include <memory>
#include <thread>

#include "commands.hpp"
#include "label_server.hpp"
#include "prefmarl/labeling.hpp"

namespace prefmarl::cli {
namespace {

struct LabelServerCommand {
  LabelServerOptions options;
  std::string criterion;
  std::string level = "agent";
  std::string suggest;
  std::vector<std::string> overrides;
};

void Serve(const LabelServerCommand& c) {
  LabelServerOptions options = c.options;
  options.level = FeedbackLevelFromString(c.level);
  std::vector<std::string> names = {c.criterion};
  if (!c.suggest.empty() && c.suggest != c.criterion) names.push_back(c.suggest);
  const auto criterion = CreateEvaluator(c.criterion, c.overrides, names);
  const auto suggest = c.suggest.empty() ? nullptr
                       : c.suggest == c.criterion ? criterion
                                                  : CreateEvaluator(c.suggest, c.overrides, names);
  // Ctrl-C and SIGTERM are taken by one thread that stops the server; every other thread
  // (the server's workers included, which inherit this mask) never sees them.
  sigset_t stop_signals;
  sigemptyset(&stop_signals);
  sigaddset(&stop_signals, SIGINT);
  sigaddset(&stop_signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &stop_signals, nullptr);

  LabelServer server(options, criterion, suggest);
  server.Bind();
  std::printf("label-server: serving %s (%s); Ctrl-C stops\n", server.Url().c_str(), server.Summary().c_str());
  std::fflush(stdout);
  std::thread stopper([&] {
    int signal_number = 0;
    sigwait(&stop_signals, &signal_number);
    server.Stop();
  });
  server.Serve();
  // Serve() also returns when listening fails; wake the stopper so that it can be joined.
  pthread_kill(stopper.native_handle(), SIGTERM);
  stopper.join();
  std::printf("label-server: stopped (%s)\n", server.Summary().c_str());
}

const CommandRegistration kLabelServer("label-server", [](CLI::App& app, const GlobalOptions&) {
  auto* cmd = app.add_subcommand("label-server", "Label episodes in a browser: replay, click pursuers good/poor");
  auto c = std::make_shared<LabelServerCommand>();
  cmd->add_option("--episodes", c->options.episodes, "Episode file (.h5) written by rollout")->required();
  cmd->add_option("--criterion", c->criterion, "Criterion the labels judge (an evaluator name, e.g. in_circle)")
      ->required();
  cmd->add_option("--out", c->options.out, "Label file (.jsonl); appended to, and resumed from when it exists")
      ->required();
  cmd->add_option("--annotator", c->options.annotator, "Your name; records get source human:<name>")
      ->capture_default_str();
  cmd->add_option("--level", c->level, "agent (each pursuer good/poor) or team (which of two episodes)")
      ->capture_default_str();
  cmd->add_option("--bind", c->options.bind, "Address to listen on; a non-loopback one needs --token")
      ->capture_default_str();
  cmd->add_option("--port", c->options.port, "TCP port (0: any free port)")->capture_default_str();
  cmd->add_option("--token", c->options.token, "Secret every request must carry (open the page at /?token=...)");
  cmd->add_option("--suggest", c->suggest, "Evaluator whose verdicts and evidence pre-fill the page");
  cmd->add_option("--set", c->overrides, "Evaluator parameter <evaluator>.<parameter>=<value> (repeatable)")
      ->check(OverrideValidator());
  cmd->callback([c] { Serve(*c); });
});

}  // namespace
}  // namespace prefmarl::cli
