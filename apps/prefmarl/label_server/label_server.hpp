// The labelling server behind `prefmarl label-server`: a person watches replayed episodes in a
// browser and labels them; every label becomes a label record (agent level) or a team-level
// record (two episodes, which team did better), appended to a JSON Lines file that
// `prefmarl import-labels` and the rest of the pipeline read unchanged.
//
// HTTP on cpp-httplib. GET / serves the page (label.js, label.css beside it), and a JSON API:
//   GET  /api/session          criterion, its description and geometry, level, annotator
//   GET  /api/episodes         every episode (agent level) or pair (team level), answered or not,
//                              the unanswered ones in serving order (queue: file order, or with
//                              an UncertaintyOrder the order its selector ranks them in), the
//                              progress (labelled and skipped counts, agreement with the
//                              suggestion), and with an UncertaintyOrder the model that ranks
//                              (its generation, the labels it was fitted on, a refit under way)
//   GET  /api/episodes/<id>    one episode's states, events, suggestion and label
//   POST /api/labels           submit one record (verdicts, a choice, or a skip: "can't tell",
//                              "about the same"); answered once it is on disk (flushed, synced)
//   POST /api/undo             remove the last record of the file (only for the tab that saved it)
//   POST /api/claim            the tab (header X-Prefmarl-Tab) labels this episode or pair now;
//                              other tabs are refused it, and see it as taken
// Every POST must come from the server's own page (Origin, Sec-Fetch-Site) or from a script.
// Every bad request gets a 4xx and {"error": "<one line naming the value and what was expected>"}.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>

#include "prefmarl/core/evaluator.hpp"
#include "prefmarl/core/feedback.hpp"

namespace prefmarl {
// Declared only: their headers include Eigen, whose parameter name _res the <resolv.h> of
// httplib.h defines as a macro, so that includers of both would depend on the order.
class QuerySelector;
class RewardModel;
struct RewardTrainingOptions;
}  // namespace prefmarl

namespace prefmarl::cli {

struct LabelServerOptions {
  // Episode file (.h5) written by `prefmarl rollout`.
  std::string episodes;
  // Label file (JSON Lines) the records are appended to. When it exists it is read first and
  // labelling continues where it stopped; it must then hold records of this criterion and level
  // for episodes of `episodes` only.
  std::string out;
  // Who labels: records get source "human:<annotator>". Letters, digits, '.', '_' and '-'.
  std::string annotator = "anonymous";
  // Agent level: one episode at a time, each pursuer good or poor. Team level: two episodes side
  // by side (episodes 2k and 2k+1 of the file, or with an uncertainty order the selector's pairs),
  // which team did better.
  FeedbackLevel level = FeedbackLevel::kAgent;
  // Address to listen on. Anything but a loopback address needs `token`.
  std::string bind = "127.0.0.1";
  // TCP port; 0 picks a free one (Port() tells which).
  int port = 8080;
  // When not empty every request must carry it: header X-Prefmarl-Token, the cookie the page gets
  // when opened with ?token=, or (GET only, nothing that writes) the query ?token=. At least 8
  // characters.
  std::string token;
  // Requests with a larger body are refused with 413.
  std::size_t max_body_bytes = 64 * 1024;
  // Worker threads answering requests.
  int threads = 16;

  // False with `*error` naming the field, its value and what is expected.
  bool IsValid(std::string* error) const;
};

// `--order uncertainty`: at start every episode of the file is encoded for `model` and scored by
// each of its members (one member for a model that is no ensemble), and the unanswered episodes
// are served in the order `selector` ranks them (its Select() over the whole pool, seeded with
// `seed`), the most wanted first. At team level the pairs are the selector's instead of the
// file's (episodes 2k and 2k+1): those of the label file's records, then the selector's proposals
// among the episodes in no pair yet, each episode in one pair, served in the selector's order
// (refitting is agent level only). No model: file order.
//
// With `refit_every` N > 0, every N verdict records saved through the server (skips do not count)
// start a refit on a thread of its own: a fresh model of the same component, parameters and
// ensemble size is fitted on every verdict record of the label file as fit-reward fits one
// (TrainRewardModel, TrainRewardEnsemble: the fixed 80/20 split, `refit_training` or fit-reward's
// defaults, seeded with `seed`), written to RefitModelPath(out), and the episodes unanswered then
// are ranked by it; the new ranking replaces the queue at once. Requests are answered from the
// old queue meanwhile; one refit runs at a time, and one that comes due during it starts when it
// ends. A refit that fails (too few labels for training and validation pairs, among others) is
// logged and the model before it keeps ranking.
struct UncertaintyOrder {
  std::string model_path;  // names the model in messages
  std::shared_ptr<RewardModel> model;
  std::shared_ptr<const QuerySelector> selector;
  uint64_t seed = 1;
  int refit_every = 0;  // 0: the model is never refitted
  std::shared_ptr<const RewardTrainingOptions> refit_training;  // null: fit-reward's defaults
};

// Where the refitted model of a server writing `out` goes: beside it, "labels.jsonl" ->
// "labels.model.h5".
std::string RefitModelPath(const std::string& out);

// Serves one labelling session. Not copyable; Serve() blocks until Stop() (from any thread).
class LabelServer {
 public:
  // `criterion` judges nothing here: it names the criterion (records get its ComponentName()) and
  // gives the page its description and its regions (Evaluator::Overlay()); the episode file's
  // environment gives the scene beneath them (RecordedScene). `suggest`, when not null,
  // pre-fills its verdicts and evidence. Reads the episode file and the label file; throws
  // ConfigError (bad options) or FileError (a file that does not fit, naming file and line).
  // With `order.model`, also refuses (before the label file is opened) a model of another
  // environment than the episodes, episodes without what it reads, refits at team level, and an input its
  // selector refuses (e.g. an ensemble of 1 for disagreement), in the selector's words; with
  // `order.refit_every`, a negative count, and a RefitModelPath(out) that is an input or no model.
  LabelServer(LabelServerOptions options, std::shared_ptr<const Evaluator> criterion,
              std::shared_ptr<const Evaluator> suggest, UncertaintyOrder order = {});
  ~LabelServer();
  LabelServer(const LabelServer&) = delete;
  LabelServer& operator=(const LabelServer&) = delete;

  // Binds the socket (not shared: a port in use is refused); throws ConfigError naming the address
  // when that fails. Returns the port.
  int Bind();
  // Answers requests until Stop(). Bind() first.
  void Serve();
  // Ends Serve(), whether it has started listening yet or not. From any thread.
  void Stop();
  // Answers one raw HTTP/1.1 request (request line, headers, body) as Serve() answers it on a
  // connection, and returns the raw response. Opens no socket and needs no Bind(): for tests and
  // the fuzz target of tests/fuzz.
  std::string Answer(const std::string& request);

  int Port() const;
  // "http://127.0.0.1:8080/" (with ?token=... when a token is set).
  std::string Url() const;
  // "in_circle, agent level: 3 of 20 episodes labelled, writing labels.jsonl", and with an
  // uncertainty order ", served by disagreement on ensemble.h5 (generation 0)", or once refitted
  // "on labels.model.h5 (generation 2, fitted on 10 labels)", and with refits ", refitted every 5
  // labels"
  std::string Summary() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace prefmarl::cli
