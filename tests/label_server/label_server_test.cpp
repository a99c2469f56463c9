// The labelling server's API through cpp-httplib's client: list, fetch, submit, undo, every bad
// request answered with a 4xx and a message, the token, a restart that resumes, team level, and
// a server killed with SIGKILL right after acknowledging whose file holds every acknowledged record.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <thread>

#include <httplib.h>
#include <nlohmann/json.hpp>

#include "label_server.hpp"
#include "prefmarl/core/episode_io.hpp"
#include "prefmarl/core/error.hpp"
#include "prefmarl/core/label_io.hpp"
#include "prefmarl/core/plugin_loader.hpp"
#include "running_server.hpp"
#include "support/process.hpp"

namespace prefmarl::cli {
namespace {

using nlohmann::json;

const std::string kDir = std::string(PREFMARL_BINARY_DIR) + "/tests/label_server";
constexpr int kEpisodes = 4;
constexpr int kPursuers = 5;

std::string Path(const std::string& name) { return kDir + "/" + name; }

// Four heuristic episodes of the default game (5 pursuers, 5 evaders), written once per test
// process (CTest runs the tests of this file in parallel processes) and removed at its exit.
const std::string& Episodes() {
  struct File {
    std::string path = Path("episodes_" + std::to_string(::getpid()) + ".h5");
    File() {
      std::filesystem::create_directories(kDir);
      const auto r = testing::RunCli("rollout --policy heuristic --episodes " + std::to_string(kEpisodes) +
                                     " --seed 5 --num-envs 1 --no-observations --out " + path);
      EXPECT_EQ(r.exit_code, 0) << r.output;
    }
    ~File() { std::filesystem::remove(path); }
  };
  static const File file;
  return file.path;
}

std::string ReadText(const std::string& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

LabelServerOptions Options(const std::string& out_name) { return ServerOptions(Episodes(), Path(out_name)); }

json Agents(const std::vector<std::string>& verdicts) {
  json agents = json::array();
  for (std::size_t i = 0; i < verdicts.size(); ++i) agents.push_back({{"agent", i}, {"verdict", verdicts[i]}});
  return agents;
}

json Submission(int64_t episode, const std::vector<std::string>& verdicts) {
  return {{"episode", episode}, {"criterion", "in_circle"}, {"agents", Agents(verdicts)}};
}

const std::vector<std::string> kOnePoor = {"good", "good", "good", "poor", "good"};

httplib::Result Post(httplib::Client& client, const std::string& path, const json& body) {
  return client.Post(path.c_str(), body.dump(), "application/json");
}

void ExpectRefused(const httplib::Result& result, int status, const std::string& part) {
  ASSERT_TRUE(result) << "no answer: " << httplib::to_string(result.error());
  EXPECT_EQ(result->status, status) << result->body;
  const json body = json::parse(result->body);
  ASSERT_TRUE(body.contains("error")) << result->body;
  EXPECT_NE(body["error"].get<std::string>().find(part), std::string::npos)
      << "'" << part << "' not in: " << body["error"];
}

TEST(LabelServer, ServesThePageAndItsScript) {
  RunningServer server(Options("page.jsonl"));
  auto client = server.Client();
  const auto page = client.Get("/");
  ASSERT_TRUE(page);
  EXPECT_EQ(page->status, 200);
  EXPECT_NE(page->body.find("<script src=\"label.js\">"), std::string::npos);
  EXPECT_NE(page->get_header_value("Content-Security-Policy").find("default-src 'self'"), std::string::npos);
  const auto script = client.Get("/label.js");
  ASSERT_TRUE(script);
  EXPECT_NE(script->body.find("textContent"), std::string::npos);
  EXPECT_EQ(script->get_header_value("Content-Type"), "application/javascript; charset=utf-8");
}

TEST(LabelServer, ListsEpisodesAndServesOneWithItsSuggestion) {
  RunningServer server(Options("list.jsonl"), InCircle());
  auto client = server.Client();
  const auto session = client.Get("/api/session");
  ASSERT_TRUE(session);
  const json s = json::parse(session->body);
  EXPECT_EQ(s["criterion"], "in_circle");
  EXPECT_EQ(s["source"], "human:tester");
  // The page draws the game's scene and the criterion's circle, as each plugin describes them.
  ASSERT_EQ(s["scene"].size(), 2u) << s["scene"];
  EXPECT_EQ(s["scene"][0]["role"], "boundary");
  EXPECT_EQ(s["scene"][0]["shape"], "rectangle");
  EXPECT_EQ(s["scene"][0]["half_width"], 1700.0);
  EXPECT_EQ(s["scene"][1]["name"], "island");
  EXPECT_EQ(s["scene"][1]["radius"], 120.0);
  ASSERT_EQ(s["overlay"].size(), 1u) << s["overlay"];
  EXPECT_EQ(s["overlay"][0]["role"], "region");
  EXPECT_EQ(s["overlay"][0]["radius"], 700.0);
  EXPECT_NE(s["description"].get<std::string>().find("circle_radius = 700"), std::string::npos) << s["description"];

  const auto list = client.Get("/api/episodes");
  ASSERT_TRUE(list);
  const json l = json::parse(list->body);
  ASSERT_EQ(l["episodes"].size(), static_cast<std::size_t>(kEpisodes));
  EXPECT_EQ(l["progress"]["labelled"], 0);
  EXPECT_EQ(l["progress"]["total"], kEpisodes);
  for (const auto& e : l["episodes"]) EXPECT_FALSE(e["labelled"].get<bool>());

  const int64_t id = l["episodes"][2]["id"];
  const auto one = client.Get(("/api/episodes/" + std::to_string(id)).c_str());
  ASSERT_TRUE(one);
  ASSERT_EQ(one->status, 200) << one->body;
  const json e = json::parse(one->body);
  const int length = e["length"];
  EXPECT_EQ(length, l["episodes"][2]["length"]);
  EXPECT_EQ(e["num_agents"], 2 * kPursuers);
  EXPECT_EQ(e["x"].size(), static_cast<std::size_t>((length + 1) * 2 * kPursuers));
  EXPECT_EQ(e["alive"].size(), e["x"].size());
  EXPECT_EQ(e["suggestion"]["source"], "in_circle");
  EXPECT_EQ(e["suggestion"]["agents"].size(), static_cast<std::size_t>(kPursuers));
  EXPECT_TRUE(e["label"].is_null());
  // Not compressed: brotli at cpp-httplib's setting takes longer than the page's whole budget.
  const auto compressed = client.Get(("/api/episodes/" + std::to_string(id)).c_str(), {{"Accept-Encoding", "br, gzip"}});
  EXPECT_FALSE(compressed->has_header("Content-Encoding"));
}

TEST(LabelServer, ASubmittedRecordIsOnDiskAndImportLabelsReadsTheFile) {
  auto options = Options("submit.jsonl");
  RunningServer server(options, InCircle());
  auto client = server.Client();
  const auto answer = Post(client, "/api/labels", Submission(1, kOnePoor));
  ASSERT_TRUE(answer);
  ASSERT_EQ(answer->status, 200) << answer->body;
  EXPECT_EQ(json::parse(answer->body)["progress"]["labelled"], 1);
  EXPECT_EQ(json::parse(answer->body)["progress"]["compared"], kPursuers);

  const auto records = ReadLabelFile(options.out);
  ASSERT_EQ(records.size(), 1u);
  EXPECT_EQ(records[0].episode, 1);
  EXPECT_EQ(records[0].dataset, EpisodeReader(options.episodes).Fingerprint());
  EXPECT_EQ(records[0].criterion, "in_circle");
  EXPECT_EQ(records[0].source, "human:tester");
  ASSERT_EQ(records[0].agents.size(), static_cast<std::size_t>(kPursuers));
  for (int i = 0; i < kPursuers; ++i) EXPECT_EQ(records[0].agents[i].verdict, i == 3 ? Verdict::kPoor : Verdict::kGood);

  const std::string imported_path = Path("imported_" + std::to_string(::getpid()) + ".jsonl");
  const auto imported = testing::RunCli("import-labels --episodes " + options.episodes + " --in " + options.out +
                                        " --criterion in_circle --source human:tester --out " + imported_path);
  std::filesystem::remove(imported_path);
  EXPECT_EQ(imported.exit_code, 0) << imported.output;
  EXPECT_NE(imported.output.find("imported 1 episodes of 4"), std::string::npos) << imported.output;

  const json list = json::parse(client.Get("/api/episodes")->body);
  EXPECT_TRUE(list["episodes"][1]["labelled"].get<bool>());
  EXPECT_FALSE(list["episodes"][0]["labelled"].get<bool>());
  const json e = json::parse(client.Get("/api/episodes/1")->body);
  EXPECT_EQ(e["label"]["agents"][3]["verdict"], "poor");
}

TEST(LabelServer, UndoRemovesTheLastRecordOnly) {
  auto options = Options("undo.jsonl");
  RunningServer server(options);
  auto client = server.Client();
  ASSERT_EQ(Post(client, "/api/labels", Submission(0, kOnePoor))->status, 200);
  ASSERT_EQ(Post(client, "/api/labels", Submission(2, {"poor", "poor", "good", "good", "good"}))->status, 200);
  const auto undone = Post(client, "/api/undo", json::object());
  ASSERT_EQ(undone->status, 200) << undone->body;
  EXPECT_EQ(json::parse(undone->body)["undone"]["episode"], 2);
  auto records = ReadLabelFile(options.out);
  ASSERT_EQ(records.size(), 1u);
  EXPECT_EQ(records[0].episode, 0);
  // The undone episode can be labelled again.
  EXPECT_EQ(Post(client, "/api/labels", Submission(2, kOnePoor))->status, 200);
  EXPECT_EQ(Post(client, "/api/undo", json::object())->status, 200);
  EXPECT_EQ(Post(client, "/api/undo", json::object())->status, 200);
  EXPECT_TRUE(ReadLabelFile(options.out).empty());
  ExpectRefused(Post(client, "/api/undo", json::object()), 409, "nothing to undo");
}

TEST(LabelServer, EveryBadRequestGetsA4xxWithAMessageAndTheFileStaysWhole) {
  auto options = Options("bad.jsonl");
  options.max_body_bytes = 4096;
  RunningServer server(options);
  auto client = server.Client();
  ASSERT_EQ(Post(client, "/api/labels", Submission(0, kOnePoor))->status, 200);
  const std::string before = ReadText(options.out);

  ExpectRefused(client.Get("/api/episodes/99"), 404, "episode 99 is not in " + options.episodes + " (4 episodes, ids 0..3)");
  ExpectRefused(client.Get("/api/episodes/abc"), 400, "episode 'abc' is not an episode id (an integer)");
  ExpectRefused(client.Get("/api/nothing"), 404, "no such resource: GET /api/nothing");
  ExpectRefused(client.Post("/api/labels", "{\"episode\": 1,", "application/json"), 400, "the body is not valid JSON");
  ExpectRefused(client.Post("/api/labels", "[1, 2]", "application/json"), 400, "the body is [1,2]; expected a JSON object");
  ExpectRefused(client.Post("/api/labels", "", "application/json"), 400, "the request has no body");
  ExpectRefused(client.Post("/api/labels", Submission(1, kOnePoor).dump(), "text/plain"), 415,
                "Content-Type 'text/plain' is not application/json");
  ExpectRefused(Post(client, "/api/labels", Submission(99, kOnePoor)), 404, "episode 99 is not in");
  json other = Submission(1, kOnePoor);
  other["criterion"] = "crossing";
  ExpectRefused(Post(client, "/api/labels", other), 400, "criterion \"crossing\" is not this server's; it labels 'in_circle'");
  json out_of_range = Submission(1, kOnePoor);
  out_of_range["agents"].push_back({{"agent", 7}, {"verdict", "good"}});
  ExpectRefused(Post(client, "/api/labels", out_of_range), 400, "agent 7 is out of range; episode 1 has pursuers 0..4");
  json negative = Submission(1, kOnePoor);
  negative["agents"][0]["agent"] = -1;
  ExpectRefused(Post(client, "/api/labels", negative), 400, "agent -1 is out of range");
  ExpectRefused(Post(client, "/api/labels", Submission(1, {"good", "good", "good", "good"})), 400,
                "pursuers 4 have no verdict; label every pursuer");
  ExpectRefused(Post(client, "/api/labels", Submission(1, {"good", "meh", "good", "good", "good"})), 400,
                "agent 1: verdict \"meh\" is not one of good, poor");
  json twice = Submission(1, kOnePoor);
  twice["agents"][1]["agent"] = 0;
  ExpectRefused(Post(client, "/api/labels", twice), 400, "agent 0 is given twice");
  json unknown = Submission(1, kOnePoor);
  unknown["note"] = "x";
  ExpectRefused(Post(client, "/api/labels", unknown), 400,
                "unknown key 'note'; valid keys are episode, criterion, agents, skip, comment");
  json both = Submission(1, kOnePoor);
  both["skip"] = "cant_tell";
  ExpectRefused(Post(client, "/api/labels", both), 400, "give either 'agents' (the verdicts) or 'skip', not both");
  ExpectRefused(Post(client, "/api/labels", {{"episode", 1}, {"criterion", "in_circle"}, {"skip", "about_the_same"}}), 400,
                "skip \"about_the_same\" is not one of cant_tell");
  json numeric_comment = Submission(1, kOnePoor);
  numeric_comment["comment"] = 5;
  ExpectRefused(Post(client, "/api/labels", numeric_comment), 400, "'comment' is 5; expected a string");
  json long_comment = Submission(1, kOnePoor);
  long_comment["comment"] = std::string(2001, 'x');
  ExpectRefused(Post(client, "/api/labels", long_comment), 400, "'comment' has 2001 bytes; at most 2000 are kept");
  json text_id = Submission(1, kOnePoor);
  text_id["episode"] = "1";
  ExpectRefused(Post(client, "/api/labels", text_id), 400, "'episode' is \"1\"; expected an integer");
  json no_agents = Submission(1, kOnePoor);
  no_agents.erase("agents");
  ExpectRefused(Post(client, "/api/labels", no_agents), 400, "the body has no 'agents' (the verdicts) or 'skip'");
  ExpectRefused(Post(client, "/api/labels", Submission(0, kOnePoor)), 409, "episode 0 is labelled already; this label is not saved");
  ExpectRefused(client.Post("/api/labels", std::string(5000, ' '), "application/json"), 413,
                "the request body is larger than 4096 bytes");
  ExpectRefused(client.Get("/api/episodes", {{"Host", "attacker.example:80"}}), 403,
                "Host 'attacker.example:80' is not a loopback address");

  EXPECT_EQ(ReadText(options.out), before);
}

TEST(LabelServer, ATokenGuardsEveryRequest) {
  auto options = Options("token.jsonl");
  options.token = "s3cret-token";
  RunningServer server(options);
  auto client = server.Client();
  ExpectRefused(client.Get("/api/episodes"), 401, "missing or wrong token");
  ExpectRefused(client.Get("/"), 401, "missing or wrong token");
  ExpectRefused(client.Get("/api/episodes", {{"X-Prefmarl-Token", "s3cret-tokeN"}}), 401, "missing or wrong token");
  EXPECT_EQ(client.Get("/api/episodes", {{"X-Prefmarl-Token", "s3cret-token"}})->status, 200);
  const auto page = client.Get("/?token=s3cret-token");
  ASSERT_EQ(page->status, 200);
  EXPECT_NE(page->get_header_value("Set-Cookie").find("prefmarl_token=s3cret-token; Path=/; HttpOnly; SameSite=Strict"),
            std::string::npos);
  EXPECT_EQ(client.Get("/label.js", {{"Cookie", "a=b; prefmarl_token=s3cret-token"}})->status, 200);
  ExpectRefused(client.Post("/api/labels", Submission(0, kOnePoor).dump(), "application/json"), 401, "token");
  // The query string opens the page; it does not allow a write.
  ExpectRefused(client.Post("/api/labels?token=s3cret-token", Submission(0, kOnePoor).dump(), "application/json"), 401,
                "a token in the query string does not allow a POST; send the X-Prefmarl-Token header");
  ExpectRefused(client.Post("/api/undo?token=s3cret-token", "{}", "application/json"), 401, "query string");
  EXPECT_EQ(ReadText(options.out), "");
  EXPECT_EQ(client.Post("/api/labels", {{"X-Prefmarl-Token", "s3cret-token"}}, Submission(0, kOnePoor).dump(),
                        "application/json")->status, 200);
  EXPECT_EQ(client.Post("/api/undo", {{"Cookie", "prefmarl_token=s3cret-token"}}, "{}", "application/json")->status, 200);
}

TEST(LabelServer, OptionsAreCheckedBeforeAnythingIsOpened) {
  auto options = Options("options.jsonl");
  std::string error;
  EXPECT_TRUE(options.IsValid(&error)) << error;
  auto expect = [&](LabelServerOptions o, const std::string& part) {
    EXPECT_FALSE(o.IsValid(&error));
    EXPECT_NE(error.find(part), std::string::npos) << error;
    EXPECT_THROW(LabelServer(o, InCircle(), nullptr), ConfigError);
  };
  auto o = options;
  o.bind = "0.0.0.0";
  expect(o, "bind '0.0.0.0' is not a loopback address; give a token (--token), which every request must then carry");
  o.token = "short";
  expect(o, "token has 5 characters; expected at least 8");
  o = options;
  o.annotator = "ana smith";
  expect(o, "annotator 'ana smith' is not a name; expected letters, digits, '.', '_' or '-'");
  o = options;
  o.out = o.episodes;
  expect(o, "is the episode file; expected a separate label file");
  o = options;
  o.port = 70000;
  expect(o, "port 70000 is outside [0, 65535]");
  o = options;
  o.bind = "::1";
  EXPECT_TRUE(o.IsValid(&error)) << error;
  EXPECT_FALSE(std::filesystem::exists(options.out));
}

TEST(LabelServer, ARestartResumesWhereThePersonStopped) {
  auto options = Options("resume.jsonl");
  {
    RunningServer first(options);
    auto client = first.Client();
    ASSERT_EQ(Post(client, "/api/labels", Submission(0, kOnePoor))->status, 200);
    ASSERT_EQ(Post(client, "/api/labels", Submission(3, {"poor", "good", "good", "good", "good"}))->status, 200);
  }
  // A write cut short leaves a line without its newline; it was never acknowledged.
  std::ofstream(options.out, std::ios::app) << "{\"schema\":1,\"episode\":1,\"crit";
  RunningServer second(options);
  auto client = second.Client();
  const json list = json::parse(client.Get("/api/episodes")->body);
  EXPECT_EQ(list["progress"]["labelled"], 2);
  EXPECT_TRUE(list["episodes"][0]["labelled"].get<bool>());
  EXPECT_FALSE(list["episodes"][1]["labelled"].get<bool>());
  EXPECT_TRUE(list["episodes"][3]["labelled"].get<bool>());
  ExpectRefused(Post(client, "/api/labels", Submission(3, kOnePoor)), 409, "episode 3 is labelled already");
  ASSERT_EQ(Post(client, "/api/labels", Submission(1, kOnePoor))->status, 200);
  const auto records = ReadLabelFile(options.out);
  ASSERT_EQ(records.size(), 3u);
  EXPECT_EQ(records[0].episode, 0);
  EXPECT_EQ(records[1].episode, 3);
  EXPECT_EQ(records[2].episode, 1);
  // Undo after the restart removes the last record, whichever session wrote it.
  ASSERT_EQ(Post(client, "/api/undo", json::object())->status, 200);
  ASSERT_EQ(Post(client, "/api/undo", json::object())->status, 200);
  ASSERT_EQ(ReadLabelFile(options.out).size(), 1u);
}

TEST(LabelServer, AFileOfAnotherCriterionOrDatasetIsRefusedAtStart) {
  auto options = Options("foreign.jsonl");
  LabelRecord record;
  record.episode = 0;
  record.criterion = "crossing";
  record.source = "crossing";
  record.agents.resize(kPursuers);
  WriteLabelFile(options.out, std::vector<LabelRecord>{record});
  try {
    LabelServer server(options, InCircle(), nullptr);
    ADD_FAILURE() << "a crossing file was accepted";
  } catch (const FileError& e) {
    EXPECT_NE(std::string(e.what()).find(options.out + ":1: the record is for criterion 'crossing'; this server labels "
                                                       "'in_circle' (give another --out)"),
              std::string::npos)
        << e.what();
  }
  record.criterion = "in_circle";
  record.episode = 12;
  WriteLabelFile(options.out, std::vector<LabelRecord>{record});
  EXPECT_THROW(LabelServer(options, InCircle(), nullptr), FileError);
  // Records of another dataset with the same episode ids.
  record.episode = 0;
  record.dataset = "another-dataset";
  WriteLabelFile(options.out, std::vector<LabelRecord>{record});
  try {
    LabelServer server(options, InCircle(), nullptr);
    ADD_FAILURE() << "labels of another dataset were accepted";
  } catch (const FileError& e) {
    EXPECT_NE(std::string(e.what()).find("the labels judge episode dataset another-dataset"), std::string::npos) << e.what();
  }
}

TEST(LabelServer, TeamLevelWritesWhichOfAPairIsBetter) {
  auto options = Options("team.jsonl");
  options.level = FeedbackLevel::kTeam;
  {
    RunningServer server(options, InCircle());
    auto client = server.Client();
    const json list = json::parse(client.Get("/api/episodes")->body);
    ASSERT_EQ(list["pairs"].size(), static_cast<std::size_t>(kEpisodes / 2));
    EXPECT_EQ(list["pairs"][1]["a"], 2);
    EXPECT_EQ(list["pairs"][1]["b"], 3);
    const json choice = {{"criterion", "in_circle"}, {"better", 3}, {"worse", 2}};
    const auto answer = Post(client, "/api/labels", choice);
    ASSERT_EQ(answer->status, 200) << answer->body;
    ExpectRefused(Post(client, "/api/labels", choice), 409, "the pair of episodes 2 and 3 is labelled already");
    ExpectRefused(Post(client, "/api/labels", {{"criterion", "in_circle"}, {"better", 1}, {"worse", 2}}), 400,
                  "episodes 1 and 2 are not a pair of this server");
    ExpectRefused(Post(client, "/api/labels", Submission(0, kOnePoor)), 400,
                  "unknown key 'agents'; valid keys are criterion, better, worse");
  }
  const auto records = ReadTeamLabelFile(options.out);
  ASSERT_EQ(records.size(), 1u);
  EXPECT_EQ(records[0].better, 3);
  EXPECT_EQ(records[0].worse, 2);
  EXPECT_EQ(records[0].source, "human:tester");
  RunningServer resumed(options);
  auto client = resumed.Client();
  const json list = json::parse(client.Get("/api/episodes")->body);
  EXPECT_TRUE(list["pairs"][1]["labelled"].get<bool>());
  EXPECT_EQ(list["pairs"][1]["better"], 3);
  EXPECT_EQ(Post(client, "/api/undo", json::object())->status, 200);
  EXPECT_TRUE(ReadTeamLabelFile(options.out).empty());
}

// "Can't tell" is a record of its own: the episode is answered (not served again, refused a second
// answer), no verdict is made of it, a restart keeps it, and undo removes it like any record.
TEST(LabelServer, ASkipIsRecordedNotServedAgainAndUndoable) {
  auto options = Options("skip.jsonl");
  {
    RunningServer server(options, InCircle());
    auto client = server.Client();
    EXPECT_EQ(json::parse(client.Get("/api/episodes")->body)["queue"], json({0, 1, 2, 3}));
    ASSERT_EQ(Post(client, "/api/labels", Submission(0, kOnePoor))->status, 200);
    const auto skipped = Post(client, "/api/labels",
                              {{"episode", 2}, {"criterion", "in_circle"}, {"skip", "cant_tell"}, {"comment", "fog"}});
    ASSERT_EQ(skipped->status, 200) << skipped->body;
    const json answer = json::parse(skipped->body);
    EXPECT_EQ(answer["record"]["skip"], "cant_tell");
    EXPECT_EQ(answer["record"]["schema"], 2);
    EXPECT_EQ(answer["record"]["comment"], "fog");
    EXPECT_EQ(answer["progress"]["labelled"], 1);
    EXPECT_EQ(answer["progress"]["skipped"], 1);
    // Agreement counts verdicts only: the skipped episode's five pursuers are not compared.
    EXPECT_EQ(answer["progress"]["compared"], kPursuers);
    const json list = json::parse(client.Get("/api/episodes")->body);
    EXPECT_EQ(list["queue"], json({1, 3}));
    EXPECT_TRUE(list["episodes"][2]["labelled"].get<bool>());
    EXPECT_EQ(list["episodes"][2]["answer"], "cant_tell");
    EXPECT_EQ(list["episodes"][0]["answer"], "verdicts");
    EXPECT_EQ(json::parse(client.Get("/api/episodes/2")->body)["label"]["skip"], "cant_tell");
    ExpectRefused(Post(client, "/api/labels", Submission(2, kOnePoor)), 409,
                  "episode 2 is skipped already; this label is not saved");
  }
  // Readers of labels for training see the verdicts only.
  const auto records = ReadLabelFile(options.out);
  ASSERT_EQ(records.size(), 1u);
  EXPECT_EQ(records[0].episode, 0);
  const auto file = ReadLabelFile(options.out, FeedbackLevel::kAgent);
  ASSERT_EQ(file.skipped.size(), 1u);
  EXPECT_EQ(file.skipped[0].episodes, std::vector<int64_t>{2});
  EXPECT_EQ(file.skipped[0].dataset, EpisodeReader(options.episodes).Fingerprint());

  RunningServer resumed(options);
  auto client = resumed.Client();
  EXPECT_EQ(json::parse(client.Get("/api/episodes")->body)["queue"], json({1, 3}));
  const auto undone = Post(client, "/api/undo", json::object());
  ASSERT_EQ(undone->status, 200) << undone->body;
  EXPECT_EQ(json::parse(undone->body)["undone"]["skip"], "cant_tell");
  EXPECT_EQ(json::parse(client.Get("/api/episodes")->body)["queue"], json({1, 2, 3}));
  EXPECT_TRUE(ReadLabelFile(options.out, FeedbackLevel::kAgent).skipped.empty());
  // A comment goes with verdicts too, and the record is then of schema 2.
  json commented = Submission(2, kOnePoor);
  commented["comment"] = "pursuer 3 idles at the edge";
  ASSERT_EQ(Post(client, "/api/labels", commented)->status, 200);
  EXPECT_EQ(ReadLabelFile(options.out).back().comment, "pursuer 3 idles at the edge");
}

TEST(LabelServer, TeamLevelAnswersAboutTheSameOrCantTell) {
  auto options = Options("team_skip.jsonl");
  options.level = FeedbackLevel::kTeam;
  RunningServer server(options);
  auto client = server.Client();
  const auto same = Post(client, "/api/labels",
                         {{"criterion", "in_circle"}, {"episodes", {1, 0}}, {"skip", "about_the_same"}});
  ASSERT_EQ(same->status, 200) << same->body;
  EXPECT_EQ(json::parse(same->body)["record"]["episodes"], json({1, 0}));
  ExpectRefused(Post(client, "/api/labels", {{"criterion", "in_circle"}, {"better", 0}, {"worse", 1}}), 409,
                "the pair of episodes 0 and 1 is skipped already");
  ExpectRefused(Post(client, "/api/labels", {{"criterion", "in_circle"}, {"episodes", {2, 1}}, {"skip", "cant_tell"}}), 400,
                "episodes 2 and 1 are not a pair of this server");
  ExpectRefused(Post(client, "/api/labels",
                     {{"criterion", "in_circle"}, {"better", 2}, {"worse", 3}, {"episodes", {2, 3}}, {"skip", "cant_tell"}}),
                400, "give either 'better' and 'worse' (a choice) or 'episodes' and 'skip', not both");
  ExpectRefused(Post(client, "/api/labels", {{"criterion", "in_circle"}, {"episodes", {2, 3}}, {"skip", "meh"}}), 400,
                "skip \"meh\" is not one of cant_tell, about_the_same");
  ASSERT_EQ(Post(client, "/api/labels", {{"criterion", "in_circle"}, {"episodes", {2, 3}}, {"skip", "cant_tell"}})->status, 200);
  const json list = json::parse(client.Get("/api/episodes")->body);
  EXPECT_EQ(list["pairs"][0]["answer"], "about_the_same");
  EXPECT_EQ(list["pairs"][1]["answer"], "cant_tell");
  EXPECT_EQ(list["queue"], json::array());
  EXPECT_EQ(list["progress"]["skipped"], 2);
  // Neither is a preference.
  EXPECT_TRUE(ReadTeamLabelFile(options.out).empty());
  EXPECT_EQ(ReadAnyLabelFile(options.out).skipped.size(), 2u);
}

TEST(LabelServer, ConcurrentRequestsAreAllAnsweredAndEverySubmitIsWrittenOnce) {
  auto options = Options("concurrent.jsonl");
  options.threads = 4;
  RunningServer server(options);
  std::atomic<int> ok{0}, conflicts{0}, failures{0};
  std::vector<std::thread> threads;
  for (int k = 0; k < 48; ++k) {
    threads.emplace_back([&, k] {
      auto client = server.Client();
      // Every episode is submitted by several threads at once: one must win, the others get 409.
      const auto r = k % 3 == 0 ? Post(client, "/api/labels", Submission(k % kEpisodes, kOnePoor))
                                : client.Get(("/api/episodes/" + std::to_string(k % kEpisodes)).c_str());
      if (!r) ++failures;
      else if (r->status == 200) ++ok;
      else if (r->status == 409) ++conflicts;
      else ++failures;
    });
  }
  for (auto& t : threads) t.join();
  EXPECT_EQ(failures, 0);
  EXPECT_EQ(ok + conflicts, 48);
  EXPECT_EQ(conflicts, 16 - kEpisodes);
  const auto records = ReadLabelFile(options.out);  // refuses a second record of one episode
  EXPECT_EQ(records.size(), static_cast<std::size_t>(kEpisodes));
}

// The command's bad input: one line naming the value, exit code 1, the label file untouched.
TEST(LabelServer, TheCommandRefusesBadInputWithOneLine) {
  const std::string out = Path("cli.jsonl");
  std::filesystem::remove(out);
  auto expect = [&](const std::string& arguments, const std::string& part) {
    const auto r = testing::RunCli("label-server --episodes " + Episodes() + " --port 0 " + arguments);
    EXPECT_EQ(r.exit_code, 1) << r.output;
    EXPECT_NE(r.output.find("prefmarl: error: " + part), std::string::npos) << r.output;
    EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;
  };
  expect("--criterion in_circle --out " + out + " --bind 0.0.0.0",
         "label-server: bind '0.0.0.0' is not a loopback address; give a token (--token)");
  expect("--criterion no_such --out " + out, "unknown evaluator 'no_such'. Available evaluator components: ");
  expect("--criterion in_circle --out " + out + " --level pairs", "unknown feedback level 'pairs'; expected agent or team");
  EXPECT_FALSE(std::filesystem::exists(out));
  // A file that is not a label file, ending without a newline, is refused and left as it was.
  const std::string text = "episode,pursuer,verdict\n3,1,poor";
  std::ofstream(out) << text;
  expect("--criterion in_circle --out " + out, out + ":1: not valid JSON");
  EXPECT_EQ(ReadText(out), text);
  // A team-level server refuses a file of agent-level records.
  LabelRecord record;
  record.criterion = "in_circle";
  record.source = "human:x";
  record.agents.resize(kPursuers);
  WriteLabelFile(out, std::vector<LabelRecord>{record});
  expect("--criterion in_circle --level team --out " + out,
         out + ":1: an agent-level record (keys 'episode'/'agents') where team-level records are expected; agent-level "
               "files are read without --level team");
}

// `prefmarl label-server` in a child process on a free loopback port, its stdout on a pipe.
class CliServer {
 public:
  CliServer(const std::string& out, const std::string& annotator) {
    const std::string episodes = Episodes();  // made here: the child only execs
    int pipe_fds[2];
    if (::pipe(pipe_fds) != 0) throw std::runtime_error("pipe failed");
    pid_ = ::fork();
    if (pid_ < 0) throw std::runtime_error("fork failed");
    if (pid_ == 0) {
      ::dup2(pipe_fds[1], STDOUT_FILENO);
      ::close(pipe_fds[0]);
      ::execl(PREFMARL_CLI, PREFMARL_CLI, "label-server", "--episodes", episodes.c_str(), "--criterion", "in_circle",
              "--out", out.c_str(), "--annotator", annotator.c_str(), "--port", "0", static_cast<char*>(nullptr));
      ::_exit(127);
    }
    ::close(pipe_fds[1]);
    stdout_ = pipe_fds[0];
    banner_ = ReadLine();
    const std::string marker = "http://127.0.0.1:";
    const std::size_t at = banner_.find(marker);
    if (at != std::string::npos) port_ = std::stoi(banner_.substr(at + marker.size()));
  }
  ~CliServer() {
    if (pid_ > 0) {
      ::kill(pid_, SIGKILL);
      ::waitpid(pid_, nullptr, 0);
    }
    ::close(stdout_);
  }
  // The next line the server prints ("" at the end of its output).
  std::string ReadLine() {
    std::string line;
    char c;
    while (::read(stdout_, &c, 1) == 1 && c != '\n') line += c;
    return line;
  }
  // Sends `signal` and waits for the process; its wait status.
  int SignalAndWait(int signal) {
    ::kill(pid_, signal);
    int status = 0;
    ::waitpid(pid_, &status, 0);
    pid_ = -1;
    return status;
  }
  const std::string& Banner() const { return banner_; }
  int Port() const { return port_; }

 private:
  pid_t pid_ = -1;
  int stdout_ = -1;
  std::string banner_;
  int port_ = -1;
};

// The CLI, killed with SIGKILL right after its last answer: no destructor, no flush runs.
TEST(LabelServer, AKilledServerKeepsEveryAcknowledgedRecord) {
  const std::string out = Path("killed.jsonl");
  std::filesystem::remove(out);
  CliServer server(out, "killed");
  ASSERT_GT(server.Port(), 0) << server.Banner();
  httplib::Client client("127.0.0.1", server.Port());
  const std::vector<std::vector<std::string>> submitted = {
      kOnePoor, {"poor", "poor", "good", "good", "good"}, {"good", "good", "good", "good", "good"}};
  for (std::size_t k = 0; k < submitted.size(); ++k) {
    const auto r = Post(client, "/api/labels", Submission(static_cast<int64_t>(k), submitted[k]));
    ASSERT_TRUE(r);
    ASSERT_EQ(r->status, 200) << r->body;
  }
  const int status = server.SignalAndWait(SIGKILL);
  EXPECT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL);

  const auto records = ReadLabelFile(out);
  ASSERT_EQ(records.size(), submitted.size());
  for (std::size_t k = 0; k < submitted.size(); ++k) {
    EXPECT_EQ(records[k].episode, static_cast<int64_t>(k));
    EXPECT_EQ(records[k].source, "human:killed");
    for (int i = 0; i < kPursuers; ++i) EXPECT_EQ(ToString(records[k].agents[i].verdict), submitted[k][i]);
  }
}

// SIGTERM and Ctrl-C stop the server cleanly (exit 0, its "stopped" line) whatever threads the
// process has: a library's threads started before the command runs (OpenBLAS's pool, when
// libblas.so.3 is OpenBLAS) would take a signal that only a mask set later keeps from them.
TEST(LabelServer, TheCommandStopsOnSigtermAndSigintWithItsStoppedLine) {
  const std::string out = Path("stopped.jsonl");
  for (const int signal : {SIGTERM, SIGINT}) {
    std::filesystem::remove(out);
    CliServer server(out, "stopper");
    ASSERT_GT(server.Port(), 0) << server.Banner();
    httplib::Client client("127.0.0.1", server.Port());
    ASSERT_EQ(Post(client, "/api/labels", Submission(0, kOnePoor))->status, 200);
    const int status = server.SignalAndWait(signal);
    EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0)
        << "signal " << signal << ": " << (WIFSIGNALED(status) ? "killed by signal " + std::to_string(WTERMSIG(status))
                                                               : "exit " + std::to_string(WEXITSTATUS(status)));
    EXPECT_EQ(server.ReadLine(), "label-server: stopped (in_circle, agent level: 1 of 4 episodes labelled, writing " +
                                     out + ")");
  }
}

// One server per port: cpp-httplib's default socket options (SO_REUSEPORT) would let a second
// one listen beside the first and take every other request.
TEST(LabelServer, APortInUseIsRefused) {
  RunningServer first(Options("port_first.jsonl"));
  auto options = Options("port_second.jsonl");
  options.port = first.Port();
  LabelServer second(options, InCircle(), nullptr);
  try {
    second.Bind();
    ADD_FAILURE() << "a second server listens on port " << options.port;
  } catch (const ConfigError& e) {
    EXPECT_EQ(std::string(e.what()), "label-server: cannot listen on 127.0.0.1:" + std::to_string(options.port) +
                                         ": the port is in use (by another label-server or another program); give "
                                         "another --port (0 picks a free one)");
  }
}

// One writer per label file: a second server on it is refused, naming the process that holds it.
TEST(LabelServer, ASecondServerOnTheSameLabelFileIsRefused) {
  const auto options = Options("shared.jsonl");
  RunningServer first(options);
  auto client = first.Client();
  ASSERT_EQ(Post(client, "/api/labels", Submission(0, kOnePoor))->status, 200);
  try {
    LabelServer second(options, InCircle(), nullptr);
    ADD_FAILURE() << "a second server opened " << options.out;
  } catch (const ConfigError& e) {
    EXPECT_EQ(std::string(e.what()), options.out + " is in use by process " + std::to_string(::getpid()) + " (lock " +
                                         options.out + ".lock); stop the label-server writing it, or give another --out");
  }
  EXPECT_EQ(ReadLabelFile(options.out).size(), 1u);
  // The lock goes with the server.
  EXPECT_EQ(Post(client, "/api/undo", json::object())->status, 200);
}

TEST(LabelServer, ALabelFileThatCannotBeWrittenIsRefusedAtStart) {
  auto options = Options("unused.jsonl");
  options.out = Path("no_such_folder/labels.jsonl");
  try {
    LabelServer server(options, InCircle(), nullptr);
    ADD_FAILURE() << "an unwritable label file was accepted";
  } catch (const FileError& e) {
    EXPECT_EQ(std::string(e.what()), options.out + ": cannot open for appending: No such file or directory");
  }
  options.out = kDir;  // a folder
  try {
    LabelServer server(options, InCircle(), nullptr);
    ADD_FAILURE() << "a folder was accepted as the label file";
  } catch (const FileError& e) {
    EXPECT_EQ(std::string(e.what()), kDir + ": cannot open for appending: Is a directory");
  }
  const std::string out = Path("cli_unwritable/labels.jsonl");
  // Bounded: a server that accepted the file would serve until stopped.
  const auto r = testing::RunCommand("timeout 60 " + std::string(PREFMARL_CLI) + " label-server --episodes " + Episodes() +
                                     " --port 0 --criterion in_circle --out " + out);
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_EQ(r.output, "prefmarl: error: " + out + ": cannot open for appending: No such file or directory\n");
}

// A chunked body has no Content-Length for cpp-httplib to check; its limit is the same.
TEST(LabelServer, AChunkedBodyHasTheSameLimit) {
  auto options = Options("chunked.jsonl");
  options.max_body_bytes = 4096;
  RunningServer server(options);
  auto client = server.Client();
  const auto chunked = [&](const std::string& body) {
    return client.Post(
        "/api/labels",
        [body](std::size_t offset, httplib::DataSink& sink) {
          if (offset < body.size()) {
            const std::size_t n = std::min<std::size_t>(1000, body.size() - offset);
            sink.write(body.data() + offset, n);
          } else {
            sink.done();
          }
          return true;
        },
        "application/json");
  };
  // 200 kB of blanks, sent in 200 chunks, then a record: refused without being kept.
  ExpectRefused(chunked(std::string(200000, ' ') + Submission(1, kOnePoor).dump()), 413,
                "the request body is larger than 4096 bytes");
  // The connection is still in step: a chunked body within the limit is read and saved.
  const auto saved = chunked(Submission(1, kOnePoor).dump());
  ASSERT_TRUE(saved);
  EXPECT_EQ(saved->status, 200) << saved->body;
  EXPECT_EQ(ReadLabelFile(options.out).size(), 1u);
}

// A page of another site cannot save or undo, whatever it sends; a script (no Origin) can.
TEST(LabelServer, WritesFromAnotherOriginAreRefused) {
  const auto options = Options("origin.jsonl");
  RunningServer server(options);
  auto client = server.Client();
  const std::string own = "http://127.0.0.1:" + std::to_string(server.Port());
  const std::string body = Submission(0, kOnePoor).dump();
  ExpectRefused(client.Post("/api/labels", {{"Origin", "http://attacker.example"}}, body, "application/json"), 403,
                "Origin 'http://attacker.example' is not this server's (" + own + "); label on this server's page");
  ExpectRefused(client.Post("/api/labels", {{"Origin", "null"}}, body, "application/json"), 403, "Origin 'null'");
  ExpectRefused(client.Post("/api/labels", {{"Sec-Fetch-Site", "cross-site"}}, body, "application/json"), 403,
                "a request from another site (Sec-Fetch-Site: cross-site) may not write");
  ExpectRefused(client.Post("/api/undo", {{"Origin", "http://localhost:1"}}, "{}", "application/json"), 403,
                "Origin 'http://localhost:1' is not this server's");
  EXPECT_EQ(ReadText(options.out), "");
  EXPECT_EQ(client.Post("/api/labels", {{"Origin", own}, {"Sec-Fetch-Site", "same-origin"}}, body, "application/json")->status,
            200);
  EXPECT_EQ(ReadLabelFile(options.out).size(), 1u);
}

// Two tabs on one server: the episode one tab shows is taken for the other, which is shown it
// as taken, cannot save it, and cannot undo the first tab's record.
TEST(LabelServer, AnEpisodeOneTabLabelsIsTakenForAnother) {
  const auto options = Options("tabs.jsonl");
  RunningServer server(options);
  auto client = server.Client();
  const httplib::Headers tab_a = {{"X-Prefmarl-Tab", "tab-a"}}, tab_b = {{"X-Prefmarl-Tab", "tab-b"}};
  const auto post = [&](const httplib::Headers& tab, const std::string& path, const json& body) {
    return client.Post(path.c_str(), tab, body.dump(), "application/json");
  };
  ASSERT_EQ(post(tab_a, "/api/claim", {{"episode", 0}})->status, 200);
  const json seen_by_b = json::parse(client.Get("/api/episodes", tab_b)->body);
  EXPECT_TRUE(seen_by_b["episodes"][0]["taken"].get<bool>());
  EXPECT_FALSE(seen_by_b["episodes"][1]["taken"].get<bool>());
  EXPECT_FALSE(json::parse(client.Get("/api/episodes", tab_a)->body)["episodes"][0]["taken"].get<bool>());
  ExpectRefused(post(tab_b, "/api/claim", {{"episode", 0}}), 409, "episode 0 is being labelled in another tab");
  ExpectRefused(post(tab_b, "/api/labels", Submission(0, kOnePoor)), 409,
                "episode 0 is being labelled in another tab; this label is not saved");
  EXPECT_EQ(post(tab_b, "/api/claim", {{"episode", 1}})->status, 200);

  ASSERT_EQ(post(tab_a, "/api/labels", Submission(0, kOnePoor))->status, 200);
  ExpectRefused(post(tab_b, "/api/labels", Submission(0, kOnePoor)), 409, "episode 0 is labelled already; this label is not saved");
  // Neither the other tab nor a script undoes the record a tab saved.
  ExpectRefused(post(tab_b, "/api/undo", json::object()), 409,
                "the last record (episode 0) was saved in another tab; it is undone only there");
  ExpectRefused(Post(client, "/api/undo", json::object()), 409, "saved in another tab");
  EXPECT_EQ(ReadLabelFile(options.out).size(), 1u);
  const auto undone = post(tab_a, "/api/undo", json::object());
  ASSERT_EQ(undone->status, 200) << undone->body;
  EXPECT_EQ(json::parse(undone->body)["undone"]["agents"][3]["verdict"], "poor");
  ExpectRefused(client.Get("/api/episodes", {{"X-Prefmarl-Tab", "a tab"}}), 400,
                "X-Prefmarl-Tab 'a tab' is not a tab id (at most 64 letters, digits, '-' or '_')");
}

}  // namespace
}  // namespace prefmarl::cli
