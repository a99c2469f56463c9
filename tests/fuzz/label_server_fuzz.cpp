// The labelling server's request handling (label_server.hpp): the input's first byte picks one of
// two servers (agent level without a token, team level with one), the rest is one raw HTTP request
// (request line, headers, body), answered in memory through LabelServer::Answer as a connection
// would be. A hostile request gets a 4xx; a 5xx (an exception escaping a handler), a malformed
// response or a crash is a finding. Both servers serve the two-episode file of the episode_file
// corpus and append to label files of their own.
#include <filesystem>
#include <memory>

#include "fuzz_target.hpp"
#include "label_server.hpp"
#include "prefmarl/core/evaluator.hpp"
#include "prefmarl/core/plugin_loader.hpp"
#include "support/process.hpp"

namespace prefmarl::cli {
namespace {

LabelServer& Server(bool team) {
  auto make = [](FeedbackLevel level, const std::string& token, const std::string& out_name) {
    LabelServerOptions options;
    options.episodes = PREFMARL_FUZZ_EPISODES;
    options.out = testing::ProcessTempDir("fuzz_label_server") + "/" + out_name;
    std::filesystem::remove(options.out);
    options.level = level;
    options.token = token;
    options.port = 0;
    options.annotator = "fuzz";
    return std::make_unique<LabelServer>(options, LoadedRegistry().Create<Evaluator>("in_circle"), nullptr);
  };
  static const auto agent = make(FeedbackLevel::kAgent, "", "agent.jsonl");
  static const auto team_level = make(FeedbackLevel::kTeam, "fuzz-token-1234", "team.jsonl");
  return team ? *team_level : *agent;
}

}  // namespace
}  // namespace prefmarl::cli

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  const std::string request(reinterpret_cast<const char*>(data) + 1, size - 1);
  const std::string response = prefmarl::cli::Server(data[0] & 1).Answer(request);
  if (response.empty()) return 0;  // not a request (httplib closes such a connection unanswered)
  prefmarl::fuzz::Require(response.rfind("HTTP/1.1 ", 0) == 0 && response.size() >= 12, "an HTTP/1.1 status line");
  const int status = std::stoi(response.substr(9, 3));
  prefmarl::fuzz::Require(status >= 100 && status < 500, "no 5xx for any request");
  return 0;
}
