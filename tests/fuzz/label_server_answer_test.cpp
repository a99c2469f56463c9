// LabelServer::Answer, the entry point of the label_server fuzz target: a raw request held in
// memory is answered as one over a connection is (status line, headers, JSON body), with the same
// checks, and a submission it accepts is on disk as over a socket.
#include <gtest/gtest.h>

#include <filesystem>

#include <nlohmann/json.hpp>

#include "label_server.hpp"
#include "prefmarl/core/evaluator.hpp"
#include "prefmarl/core/label_io.hpp"
#include "prefmarl/core/plugin_loader.hpp"
#include "support/process.hpp"

namespace prefmarl::cli {
namespace {

struct Answered {
  std::string status_line;
  nlohmann::json body;
};

Answered Split(const std::string& response) {
  const std::size_t line_end = response.find("\r\n");
  const std::size_t body_start = response.find("\r\n\r\n");
  if (line_end == std::string::npos || body_start == std::string::npos) return {response, nullptr};
  return {response.substr(0, line_end), nlohmann::json::parse(response.substr(body_start + 4))};
}

std::string Request(const std::string& method, const std::string& path, const std::string& host,
                    const std::string& body = "") {
  std::string request = method + " " + path + " HTTP/1.1\r\nHost: " + host + "\r\n";
  if (!body.empty()) {
    request += "Content-Type: application/json\r\nContent-Length: " + std::to_string(body.size()) + "\r\n";
  }
  return request + "\r\n" + body;
}

LabelServerOptions Options(const std::string& out_name) {
  LabelServerOptions options;
  options.episodes = std::string(PREFMARL_FUZZ_CORPUS) + "/episode_file/two_episodes.h5";
  options.out = testing::ProcessTempDir("label_server_answer") + "/" + out_name;
  std::filesystem::remove(options.out);
  options.port = 0;
  return options;
}

TEST(LabelServerAnswer, AnswersARawRequestAsAConnectionWould) {
  const LabelServerOptions options = Options("labels.jsonl");
  LabelServer server(options, LoadedRegistry().Create<Evaluator>("in_circle"), nullptr);

  const Answered session = Split(server.Answer(Request("GET", "/api/session", "127.0.0.1:8080")));
  EXPECT_EQ(session.status_line, "HTTP/1.1 200 OK");
  EXPECT_EQ(session.body["criterion"], "in_circle");

  const Answered foreign = Split(server.Answer(Request("GET", "/api/session", "attacker.example")));
  EXPECT_EQ(foreign.status_line, "HTTP/1.1 403 Forbidden");
  EXPECT_TRUE(foreign.body.contains("error"));

  const std::string submission =
      R"({"episode":1,"criterion":"in_circle","agents":[{"agent":0,"verdict":"good"},{"agent":1,"verdict":"poor"}]})";
  const Answered saved = Split(server.Answer(Request("POST", "/api/labels", "127.0.0.1", submission)));
  EXPECT_EQ(saved.status_line, "HTTP/1.1 200 OK") << saved.body;
  const std::vector<LabelRecord> records = ReadLabelFile(options.out);
  ASSERT_EQ(records.size(), 1u);
  EXPECT_EQ(records[0].episode, 1);
  EXPECT_EQ(records[0].agents[1].verdict, Verdict::kPoor);
}

// Found by the label_server fuzz target (corpus/label_server/number_overflow.http): a number too
// large for a double in a submission escaped nlohmann's out_of_range, answered 500.
TEST(LabelServerAnswer, ASubmissionWithANumberTooLargeIsRefusedWith400) {
  const LabelServerOptions options = Options("overflow.jsonl");
  LabelServer server(options, LoadedRegistry().Create<Evaluator>("in_circle"), nullptr);
  const Answered refused = Split(server.Answer(Request("POST", "/api/labels", "127.0.0.1",
                                                       R"({"episode":1e400,"criterion":"in_circle","agents":[]})")));
  EXPECT_EQ(refused.status_line, "HTTP/1.1 400 Bad Request");
  EXPECT_EQ(refused.body["error"],
            "the body is not valid JSON ([json.exception.out_of_range.406] number overflow parsing '1e400')");
  EXPECT_FALSE(std::filesystem::exists(options.out) && std::filesystem::file_size(options.out) > 0);
}

// Found by the label_server fuzz target (corpus/label_server/invalid_utf8_path.http): a path that
// is not UTF-8, quoted in the 404's message, made nlohmann throw while the answer was written,
// outside every handler, which ended the server (std::terminate).
TEST(LabelServerAnswer, APathThatIsNotUtf8IsAnswered404) {
  LabelServer server(Options("not_utf8.jsonl"), LoadedRegistry().Create<Evaluator>("in_circle"), nullptr);
  const Answered missing = Split(server.Answer(Request("GET", "/\xA3", "127.0.0.1")));
  EXPECT_EQ(missing.status_line, "HTTP/1.1 404 Not Found");
  EXPECT_EQ(missing.body["error"], "no such resource: GET /\uFFFD");
  EXPECT_EQ(Split(server.Answer(Request("GET", "/api/session", "127.0.0.1"))).status_line, "HTTP/1.1 200 OK");
}

}  // namespace
}  // namespace prefmarl::cli
