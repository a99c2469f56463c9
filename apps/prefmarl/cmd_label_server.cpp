// `prefmarl label-server`: a person labels episodes in a browser (label_server/label_server.hpp);
// the labels are written as label records that import-labels and the pipeline read unchanged.
#include <fcntl.h>
#include <signal.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <memory>
#include <thread>

#include "commands.hpp"
#include "label_server.hpp"
#include "prefmarl/error.hpp"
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
  const auto criterion = CreateEvaluator(c.criterion, c.overrides, names);
  const auto suggest = c.suggest.empty() ? nullptr
                       : c.suggest == c.criterion ? criterion
                                                  : CreateEvaluator(c.suggest, c.overrides, names);
  LabelServer server(options, criterion, suggest);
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
  cmd->add_option("--set", c->overrides, "Evaluator parameter <evaluator>.<parameter>=<value> (repeatable)")
      ->check(OverrideValidator());
  cmd->callback([c] { Serve(*c); });
});

}  // namespace
}  // namespace prefmarl::cli
