// The labelling server behind `prefmarl label-server`: a person watches replayed episodes in a
// browser and labels them; every label becomes a label record (agent level) or a team-level
// record (two episodes, which team did better), appended to a JSON Lines file that
// `prefmarl import-labels` and the rest of the pipeline read unchanged.
//
// HTTP on cpp-httplib. GET / serves the page (label.js, label.css beside it), and a JSON API:
//   GET  /api/session          criterion, its description and geometry, level, annotator
//   GET  /api/episodes         every episode (agent level) or pair (team level), answered or not,
//                              the unanswered ones in serving order (queue), and the progress
//                              (labelled and skipped counts, agreement with the suggestion)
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
#include <memory>
#include <string>

#include "prefmarl/evaluator.hpp"
#include "prefmarl/feedback.hpp"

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
  // by side (episodes 2k and 2k+1 of the file), which team did better.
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

// Serves one labelling session. Not copyable; Serve() blocks until Stop() (from any thread).
class LabelServer {
 public:
  // `criterion` judges nothing here: it names the criterion (records get its ComponentName()) and
  // gives the page its description and its regions (Evaluator::Overlay()); the episode file's
  // environment gives the scene beneath them (RecordedScene). `suggest`, when not null,
  // pre-fills its verdicts and evidence. Reads the episode file and the label file; throws
  // ConfigError (bad options) or FileError (a file that does not fit, naming file and line).
  LabelServer(LabelServerOptions options, std::shared_ptr<const Evaluator> criterion,
              std::shared_ptr<const Evaluator> suggest);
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
  // "in_circle, agent level: 3 of 20 episodes labelled, writing labels.jsonl"
  std::string Summary() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace prefmarl::cli
