#include "label_server.hpp"

// Before httplib.h: its <resolv.h> defines _res, a parameter name in Eigen's headers.
#include "prefmarl/core/query_selector.hpp"
#include "prefmarl/reward/reward_ensemble.hpp"
#include "prefmarl/reward/reward_training.hpp"

#include <arpa/inet.h>
#include <sys/socket.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <map>
#include <mutex>
#include <optional>
#include <thread>
#include <utility>
#include <variant>
#include <vector>

#include <httplib.h>
#include <nlohmann/json.hpp>
#include <yaml-cpp/yaml.h>

#include "label_journal.hpp"
#include "label_page.hpp"
#include "prefmarl/core/environment.hpp"
#include "prefmarl/core/episode_io.hpp"
#include "prefmarl/core/error.hpp"
#include "prefmarl/core/label_io.hpp"
#include "prefmarl/core/logging.hpp"
#include "prefmarl/core/output_file.hpp"
#include "prefmarl/core/plugin_loader.hpp"

namespace prefmarl::cli {
namespace {

using nlohmann::json;
using nlohmann::ordered_json;

constexpr std::size_t kMinTokenLength = 8;
constexpr const char* kTokenHeader = "X-Prefmarl-Token";
constexpr const char* kTokenCookie = "prefmarl_token";
// The page names its tab in this header, so that two tabs never label one episode at once.
constexpr const char* kTabHeader = "X-Prefmarl-Tab";
constexpr std::size_t kMaxTabIdLength = 64;
// A tab's claim on what it shows lapses when the tab has not renewed it for this long (the page
// renews it every 20 s while it is open), so a closed tab holds nothing for long.
constexpr std::chrono::seconds kClaimLease{60};
// A comment is a note, not a document: longer ones are refused rather than cut.
constexpr std::size_t kMaxCommentBytes = 2000;

// A request that is answered with `status` and {"error": message}.
struct RequestError {
  int status;
  std::string message;
};

bool IsLoopback(const std::string& address) {
  if (address == "localhost") return true;
  in_addr v4{};
  if (::inet_pton(AF_INET, address.c_str(), &v4) == 1) return (ntohl(v4.s_addr) >> 24) == 127;
  in6_addr v6{};
  return ::inet_pton(AF_INET6, address.c_str(), &v6) == 1 && IN6_IS_ADDR_LOOPBACK(&v6);
}

bool IsAnnotatorName(const std::string& name) {
  return !name.empty() && std::all_of(name.begin(), name.end(), [](unsigned char c) {
    return std::isalnum(c) || c == '.' || c == '_' || c == '-';
  });
}

// The tab a request comes from ("" when it names none: a script).
std::string TabOf(const httplib::Request& request) {
  const std::string tab = request.get_header_value(kTabHeader);
  const bool valid = tab.size() <= kMaxTabIdLength && std::all_of(tab.begin(), tab.end(), [](unsigned char c) {
                       return std::isalnum(c) || c == '_' || c == '-';
                     });
  if (!valid) {
    throw RequestError{400, std::string(kTabHeader) + " '" + tab + "' is not a tab id (at most " +
                                std::to_string(kMaxTabIdLength) + " letters, digits, '-' or '_')"};
  }
  return tab;
}

// cpp-httplib's server, able to answer a request held in memory (LabelServer::Answer).
class InMemoryServer : public httplib::Server {
 public:
  std::string Answer(const std::string& request) {
    // One request in, its response out; the stream is never a socket.
    class Buffers : public httplib::Stream {
     public:
      explicit Buffers(const std::string& in) : in_(in) {}
      bool is_readable() const override { return true; }
      bool is_writable() const override { return true; }
      ssize_t read(char* ptr, size_t size) override {
        const size_t n = std::min(size, in_.size() - position_);
        std::copy_n(in_.data() + position_, n, ptr);
        position_ += n;
        return static_cast<ssize_t>(n);
      }
      ssize_t write(const char* ptr, size_t size) override {
        out.append(ptr, size);
        return static_cast<ssize_t>(size);
      }
      void get_remote_ip_and_port(std::string& ip, int& port) const override {
        ip = "127.0.0.1";
        port = 0;
      }
      void get_local_ip_and_port(std::string& ip, int& port) const override { get_remote_ip_and_port(ip, port); }
      socket_t socket() const override { return INVALID_SOCKET; }
      std::string out;

     private:
      const std::string& in_;
      size_t position_ = 0;
    } stream(request);
    bool connection_closed = false;
    process_request(stream, true, connection_closed, nullptr);
    return stream.out;
  }
};

// Compares without an early exit, so the answer time does not tell how much of a guess was right.
bool SameToken(const std::string& given, const std::string& token) {
  unsigned char differ = given.size() == token.size() ? 0 : 1;
  for (std::size_t i = 0; i < given.size(); ++i) differ |= given[i] ^ token[i % token.size()];
  return differ == 0;
}

std::string CookieValue(const httplib::Request& request, const std::string& name) {
  const std::string cookies = request.get_header_value("Cookie");
  std::size_t start = 0;
  while (start < cookies.size()) {
    const std::size_t end = std::min(cookies.find(';', start), cookies.size());
    std::string item = cookies.substr(start, end - start);
    item.erase(0, item.find_first_not_of(' '));
    if (item.rfind(name + "=", 0) == 0) return item.substr(name.size() + 1);
    start = end + 1;
  }
  return {};
}

double Rounded(double value, double unit) { return std::round(value / unit) * unit; }

json ParseBody(const std::string& text) {
  if (text.empty()) throw RequestError{400, "the request has no body; expected a JSON object"};
  json body;
  try {
    body = json::parse(text);
  } catch (const json::exception& e) {  // parse_error, or out_of_range for a number such as 1e400
    throw RequestError{400, std::string("the body is not valid JSON (") + e.what() + ")"};
  }
  if (!body.is_object()) throw RequestError{400, "the body is " + body.dump() + "; expected a JSON object"};
  return body;
}

void CheckKeys(const json& body, const std::vector<std::string>& allowed) {
  for (const auto& item : body.items()) {
    if (std::find(allowed.begin(), allowed.end(), item.key()) == allowed.end()) {
      std::string names;
      for (const auto& name : allowed) names += (names.empty() ? "" : ", ") + name;
      throw RequestError{400, "unknown key '" + item.key() + "'; valid keys are " + names};
    }
  }
}

const json& Field(const json& body, const std::string& key) {
  const auto it = body.find(key);
  if (it == body.end()) throw RequestError{400, "the body has no '" + key + "'"};
  return *it;
}

int64_t IntegerField(const json& value, const std::string& key) {
  if (!value.is_number_integer() || (value.is_number_unsigned() && value.get<uint64_t>() > INT64_MAX)) {
    throw RequestError{400, "'" + key + "' is " + value.dump() + "; expected an integer"};
  }
  return value.get<int64_t>();
}

// What the uncertainty order ranks: every episode of the file, in file order, encoded for the
// model, and the selector's input of them scored by each of its members.
struct ScoredPool {
  RewardData data;
  SelectionInput selection;
};

// Refuses a model of another environment than the episodes, and episodes without what the model
// reads.
ScoredPool ScorePool(const std::string& episodes_path, const UncertaintyOrder& order) {
  RewardModel& model = *order.model;
  const std::string context = "label-server: --model " + order.model_path;
  const EpisodeFileHeader header = EpisodeReader(episodes_path).Header();
  try {
    model.CheckEnvironment(*LoadedRegistry().Create<Environment>(header.environment, YAML::Load(header.params_yaml)));
  } catch (const ConfigError& e) {
    throw ConfigError(context + " does not fit " + episodes_path + ": " + e.what());
  }
  RewardData data;
  try {
    data = LoadEpisodes(episodes_path, model);
  } catch (const FileError& e) {
    throw FileError(context + " does not fit " + episodes_path + ": " + e.what());
  }
  SelectionInput selection = SelectionOver(data, FeedbackLevel::kAgent, MemberRewards(model, data));
  return {std::move(data), std::move(selection)};
}

// The labelled episodes of `pool` with their records, in pool order, as LoadRewardData gives them
// to fit-reward: what a refit trains on. Every record's episode is in the pool (the server checks).
RewardData LabelledPart(const RewardData& pool, const std::vector<LabelRecord>& records, const std::string& criterion) {
  std::map<int64_t, const LabelRecord*> record_of;
  for (const LabelRecord& r : records) record_of.emplace(r.episode, &r);
  RewardData data;
  data.episodes_path = pool.episodes_path;
  data.dataset = pool.dataset;
  data.criterion = criterion;
  data.inputs = pool.inputs;
  for (const EncodedEpisode& episode : pool.episodes) {
    const auto it = record_of.find(episode.id);
    if (it == record_of.end()) continue;
    data.index.emplace(episode.id, data.episodes.size());
    data.episodes.push_back(episode);
    data.labels.push_back(*it->second);
  }
  return data;
}

// Thrown from a refit's epoch callback when the server stops, so that stopping never waits for a fit.
struct RefitCancelled {};

}  // namespace

bool LabelServerOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& text) {
    *error = text;
    return false;
  };
  if (episodes.empty()) return fail("episodes is empty; expected an episode file (.h5)");
  if (out.empty()) return fail("out is empty; expected a label file (.jsonl)");
  if (out == episodes) return fail("out '" + out + "' is the episode file; expected a separate label file");
  if (!IsAnnotatorName(annotator)) {
    return fail("annotator '" + annotator + "' is not a name; expected letters, digits, '.', '_' or '-'");
  }
  if (port < 0 || port > 65535) return fail("port " + std::to_string(port) + " is outside [0, 65535]");
  if (!token.empty() && token.size() < kMinTokenLength) {
    return fail("token has " + std::to_string(token.size()) + " characters; expected at least " +
                std::to_string(kMinTokenLength));
  }
  if (!IsLoopback(bind) && token.empty()) {
    return fail("bind '" + bind + "' is not a loopback address; give a token (--token), which every request must then carry");
  }
  if (max_body_bytes == 0) return fail("max_body_bytes is 0; expected a positive size");
  if (threads < 1) return fail("threads is " + std::to_string(threads) + "; expected at least 1");
  return true;
}

struct LabelServer::Impl {
  struct Entry {
    int64_t index = 0;  // position in the episode file
    int64_t id = 0;
    int length = 0;
    int pursuers = 0;
    Outcome outcome = Outcome::kTimeout;
    std::optional<LabelRecord> suggestion;
  };

  LabelServerOptions options;
  std::shared_ptr<const Evaluator> criterion, suggest;
  UncertaintyOrder order;
  // With an uncertainty order: the episodes encoded for the model, which every ranking scores.
  RewardData pool_data;
  bool team = false;
  std::string description;
  // What the page draws beneath the tracks: the environment's scene, then the criterion's regions.
  Scene scene, overlay;

  EpisodeReader reader;
  mutable std::mutex reader_mutex;  // HDF5 reads are not made from two threads at once
  // The dataset's fingerprint, written into every record; taken once, as the reader computes it
  // on first use for old files.
  std::string fingerprint;
  std::vector<Entry> entries;
  std::map<int64_t, std::size_t> entry_of_id;
  // Team level: the pairs served, as positions in `entries`, and each position's pair (kNoPair:
  // none). File order: episodes 2k and 2k+1. An uncertainty order: the pairs of the label file's
  // records, then those the selector proposes (ProposePairs). No episode is in two pairs.
  static constexpr std::size_t kNoPair = SIZE_MAX;
  std::vector<std::pair<std::size_t, std::size_t>> pairs;
  std::vector<std::size_t> pair_of;

  // One record of the label file: a verdict (agent level), a choice (team level) or a skip, all
  // of which answer their episode (pair), so that it is not asked again.
  struct Answer {
    std::size_t item = 0;
    std::variant<LabelRecord, TeamLabelRecord, SkipRecord> record;
    // The tab that saved it ("" for records read at start or sent by a script): undo removes a
    // record only for the tab that saved it.
    std::string tab;
    const SkipRecord* Skip() const { return std::get_if<SkipRecord>(&record); }
    std::string Line() const {
      return std::visit([](const auto& r) { return ToJsonLine(r); }, record);
    }
  };

  // Guarded by `mutex`: the records of the file in file order, and the journal that holds them.
  mutable std::mutex mutex;
  LabelJournal journal;
  std::vector<Answer> answers;
  std::map<std::size_t, std::size_t> answer_of_item;  // item -> its position in `answers`
  // What each open tab is labelling (an episode's position, or a pair at team level).
  struct Claim {
    std::size_t item;
    std::chrono::steady_clock::time_point renewed;
  };
  std::map<std::string, Claim> claims;
  // With an uncertainty order, every item in the order it is served (answered ones are passed
  // over); empty for file order. A refit replaces it whole.
  std::vector<std::size_t> ranked;
  // The model that ranked `ranked`: generation 0 is --model, each refit adds one; `fitted_on`
  // counts the verdict records a refit trained on (not known for --model).
  int generation = 0;
  std::size_t fitted_on = 0;
  std::size_t verdicts_since_refit = 0;  // saved through this server since the last refit began
  bool refitting = false;
  ordered_json last_refit;  // null, or the last refit's labels, outcome and error
  std::condition_variable refit_due;  // signalled by a save of a verdict record, and by stopping
  std::atomic<bool> stopping{false};
  std::thread refitter;  // with order.refit_every: RefitLoop()

  InMemoryServer http;
  int port = -1;
  // Taken (-1) by the first Stop(), or by Serve() when listening ends, so that the socket is shut
  // down once and never after cpp-httplib closed it.
  std::atomic<int> listen_socket{-1};

  Impl(LabelServerOptions o, std::shared_ptr<const Evaluator> c, std::shared_ptr<const Evaluator> s, UncertaintyOrder u,
       std::optional<ScoredPool> pool)
      : options(std::move(o)), criterion(std::move(c)), suggest(std::move(s)), order(std::move(u)),
        team(options.level == FeedbackLevel::kTeam), reader(options.episodes), fingerprint(reader.Fingerprint()),
        journal(options.out) {
    Describe();
    LoadEpisodes();
    LoadRecords();
    if (pool && team) {
      pool_data = std::move(pool->data);
      // The pairs of the label file are answered; the selector's come first.
      const std::size_t answered = pairs.size();
      ranked = ProposePairs(pool->selection);
      for (std::size_t item = 0; item < answered; ++item) ranked.push_back(item);
    } else if (pool) {
      pool_data = std::move(pool->data);
      const int unanswered = MarkAnswered(pool->selection);
      ranked = Ranking(pool->selection, unanswered);
    }
    Routes();
    if (order.refit_every > 0) refitter = std::thread([this] { RefitLoop(); });
  }

  ~Impl() {
    {
      std::lock_guard lock(mutex);
      stopping = true;
    }
    refit_due.notify_all();
    if (refitter.joinable()) refitter.join();
  }

  // Caller holds `mutex` (or is the constructor). Marks the answered episodes of `pool` labelled;
  // returns how many are not.
  int MarkAnswered(SelectionInput& pool) const {
    int unanswered = 0;
    for (std::size_t item = 0; item < NumItems(); ++item) {
      pool.labelled[item] = Answered(item) ? 1 : 0;
      unanswered += Answered(item) ? 0 : 1;
    }
    return unanswered;
  }

  // The selector's ranking of the `unanswered` episodes `pool` leaves unlabelled, most wanted
  // first, then the labelled ones in file order (served again only when their record is undone).
  std::vector<std::size_t> Ranking(const SelectionInput& pool, int unanswered) const {
    std::vector<std::size_t> ranking;
    if (unanswered > 0) {
      for (const Query& query : order.selector->Select(pool, unanswered, order.seed)) {
        ranking.push_back(entry_of_id.at(query.episode));
      }
    }
    for (std::size_t item = 0; item < NumItems(); ++item) {
      if (pool.labelled[item]) ranking.push_back(item);
    }
    return ranking;
  }

  // Team level with an uncertainty order: pairs of the episodes in no pair yet, as the selector
  // proposes them from `pool` (every episode, scored), each episode in one pair: the selector is
  // asked for half as many pairs as there are free episodes among the free ones, the pairs whose
  // episodes are both still free are kept in its order, and so on until fewer than two are free.
  // Returns the kept pairs' items, most wanted first.
  std::vector<std::size_t> ProposePairs(const SelectionInput& pool) {
    std::vector<std::size_t> proposed;
    const std::size_t E = pool.episodes.size(), P = static_cast<std::size_t>(pool.agents);
    while (true) {
      SelectionInput free;
      free.level = FeedbackLevel::kTeam;
      free.members = pool.members;
      free.agents = pool.agents;
      std::vector<std::size_t> positions;
      for (std::size_t e = 0; e < E; ++e) {
        if (pair_of[e] == kNoPair) positions.push_back(e);
      }
      if (positions.size() < 2) break;
      for (const std::size_t e : positions) free.episodes.push_back(pool.episodes[e]);
      free.labelled.assign(positions.size(), 0);
      for (int k = 0; k < pool.members; ++k) {
        for (const std::size_t e : positions) {
          const auto first = pool.rewards.begin() + static_cast<std::ptrdiff_t>((static_cast<std::size_t>(k) * E + e) * P);
          free.rewards.insert(free.rewards.end(), first, first + static_cast<std::ptrdiff_t>(P));
        }
      }
      for (const Query& query : order.selector->Select(free, static_cast<int>(positions.size() / 2), order.seed)) {
        const std::size_t a = entry_of_id.at(query.episode), b = entry_of_id.at(query.other);
        if (pair_of[a] == kNoPair && pair_of[b] == kNoPair) proposed.push_back(AddPair(a, b));
      }
    }
    return proposed;
  }

  // Makes the episodes at positions a and b a pair; returns its item.
  std::size_t AddPair(std::size_t a, std::size_t b) {
    pair_of[a] = pair_of[b] = pairs.size();
    pairs.emplace_back(a, b);
    return pairs.size() - 1;
  }

  // The refit thread: waits until order.refit_every verdict records were saved since the last
  // refit began, then refits on every verdict record of the file so far.
  void RefitLoop() {
    std::unique_lock lock(mutex);
    while (true) {
      refit_due.wait(lock, [&] { return stopping || verdicts_since_refit >= static_cast<std::size_t>(order.refit_every); });
      if (stopping) return;
      verdicts_since_refit = 0;
      refitting = true;
      std::vector<LabelRecord> records;
      for (const Answer& answer : answers) {
        if (const auto* record = std::get_if<LabelRecord>(&answer.record)) records.push_back(*record);
      }
      lock.unlock();
      RefitOutcome outcome = Refit(records);
      lock.lock();
      refitting = false;
      last_refit = {{"labels", records.size()}, {"outcome", outcome.outcome}, {"error", outcome.error}};
      if (outcome.ranking) {
        ranked = std::move(*outcome.ranking);
        ++generation;
        fitted_on = records.size();
      }
    }
  }

  struct RefitOutcome {
    std::optional<std::vector<std::size_t>> ranking;  // the new model's, when it was fitted
    std::string outcome;                              // "fitted", "skipped", "failed" or "cancelled"
    std::string error;
  };

  // A model of --model's component, parameters and ensemble size fitted on `records` as fit-reward
  // fits one, written to RefitModelPath(), and its ranking of the episodes unanswered now; no
  // ranking (logged) when the fit fails or the server stops.
  RefitOutcome Refit(const std::vector<LabelRecord>& records) {
    const std::string path = RefitModelPath(options.out);
    const auto start = std::chrono::steady_clock::now();
    try {
      const RewardData data = LabelledPart(pool_data, records, Criterion());
      const YAML::Node params = YAML::Clone(order.model->ResolvedParams().Yaml());
      std::shared_ptr<RewardModel> model;
      std::shared_ptr<RewardEnsemble> ensemble;
      if (const auto* given = dynamic_cast<const RewardEnsemble*>(order.model.get())) {
        ensemble = std::make_shared<RewardEnsemble>(LoadedRegistry(), order.model->ComponentName(), params, given->Size());
        model = ensemble;
      } else {
        model = LoadedRegistry().Create<RewardModel>(order.model->ComponentName(), params);
      }
      RewardTrainingOptions training = order.refit_training ? *order.refit_training : RewardTrainingOptions{};
      training.level = FeedbackLevel::kAgent;
      training.seed = order.seed;
      training.on_epoch = [this](const ordered_json&) {
        if (stopping) throw RefitCancelled{};
      };
      Log().info("label-server: refitting {} on {} labels of {}", order.model->ComponentName(), records.size(), options.out);
      model->Configure(data.inputs, training.seed);  // as LoadRewardData configures fit-reward's model
      if (ensemble) {
        TrainRewardEnsemble(*ensemble, data, training);
      } else {
        TrainRewardModel(*model, data, training);
      }
      SelectionInput pool = SelectionOver(pool_data, FeedbackLevel::kAgent, MemberRewards(*model, pool_data));
      {
        std::lock_guard lock(reader_mutex);  // HDF5 is called from one thread at a time
        model->Save(path, {{"episodes", options.episodes},
                           {"dataset", fingerprint},
                           {"criterion", Criterion()},
                           {"feedback_level", ToString(FeedbackLevel::kAgent)}});
      }
      int unanswered = 0;
      {
        std::lock_guard lock(mutex);
        unanswered = MarkAnswered(pool);
      }
      std::vector<std::size_t> ranking = Ranking(pool, unanswered);
      Log().info("label-server: generation {} fitted on {} labels in {:.1f} s, written to {}; it ranks the {} episodes "
                 "left",
                 generation + 1, records.size(),
                 std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), path, unanswered);
      return {std::move(ranking), "fitted", ""};
    } catch (const RefitCancelled&) {
      return {std::nullopt, "cancelled", ""};
    } catch (const ConfigError& e) {
      // Too few labels for both training and validation pairs, mostly: more labels mend it.
      Log().warn("label-server: refit on {} labels skipped: {}; generation {} keeps ranking, the next refit comes after "
                 "{} more labels",
                 records.size(), e.what(), generation, order.refit_every);
      return {std::nullopt, "skipped", e.what()};
    } catch (const std::exception& e) {
      Log().error("label-server: refit on {} labels failed: {}; generation {} keeps ranking, the next refit comes after "
                  "{} more labels",
                  records.size(), e.what(), generation, order.refit_every);
      return {std::nullopt, "failed", e.what()};
    }
  }

  const std::string& Criterion() const { return criterion->ComponentName(); }
  std::string Source() const { return "human:" + options.annotator; }

  void Describe() {
    const ComponentInfo& info = LoadedRegistry().Find(criterion->InterfaceName(), Criterion());
    description = info.summary + ".";
    std::string settings;
    for (const auto& spec : info.params) {
      settings += (settings.empty() ? " Parameters: " : "; ") + spec.name + " = " +
                  YAML::Dump(criterion->ResolvedParams().Yaml()[spec.name]) + " (" + spec.doc + ")";
    }
    description += settings + (settings.empty() ? "" : ".");
    scene = RecordedScene(LoadedRegistry(), reader.Header().environment, reader.Header().params_yaml);
    overlay = criterion->Overlay();
  }

  void LoadEpisodes() {
    for (int64_t i = 0; i < reader.NumEpisodes(); ++i) {
      const EpisodeRecord record = reader.Read(i);
      Entry entry{i, record.id, record.length, record.num_learning, record.outcome, std::nullopt};
      if (suggest) entry.suggestion = suggest->Evaluate(record);
      if (!entry_of_id.emplace(record.id, entries.size()).second) {
        throw FileError(options.episodes + ": episode id " + std::to_string(record.id) + " appears twice");
      }
      entries.push_back(std::move(entry));
    }
    if (entries.empty()) throw FileError(options.episodes + ": holds no episodes; nothing to label");
    if (team && entries.size() < 2) {
      throw FileError(options.episodes + ": holds 1 episode; team-level labelling compares two");
    }
    pair_of.assign(entries.size(), kNoPair);
    if (team && !order.model) {
      for (std::size_t k = 0; 2 * k + 1 < entries.size(); ++k) AddPair(2 * k, 2 * k + 1);
    }
  }

  bool IsRecordLine(const std::string& line) const {
    const auto parses = [&](auto parse) {
      try {
        parse(line, options.out);
        return true;
      } catch (const FileError&) {
        return false;
      }
    };
    return parses(ParseSkipLine) || (team ? parses(ParseTeamLabelLine) : parses(ParseLabelLine));
  }

  // A last line without a newline is kept when it is a record (a file written by hand) and cut
  // off when it is not but every line before it is (a write cut short, never acknowledged). A
  // file that is no label file at all is left as it is, for ReadLabelFile to refuse by line.
  void SettleUnfinishedLine() {
    const std::string& last = journal.UnfinishedLine();
    if (last.empty()) return;
    if (IsRecordLine(last)) {
      journal.KeepUnfinishedLine();
      return;
    }
    for (const auto& line : journal.FinishedLines()) {
      if (line.find_first_not_of(" \t\r") != std::string::npos && !IsRecordLine(line)) return;
    }
    Log().warn("{}: cut off an unfinished last line (a write cut short, never acknowledged): {}", options.out, last);
    journal.DropUnfinishedLine();
  }

  void LoadRecords() {
    SettleUnfinishedLine();
    LabelFileRecords file = ReadLabelFile(options.out, options.level);
    RequireLabelsMatchDataset(file.agent, options.out, fingerprint, options.episodes);
    const auto where = [&](int line) { return options.out + ":" + std::to_string(line); };
    const auto check_dataset = [&](const std::string& dataset, int line) {
      if (!dataset.empty() && dataset != fingerprint) {
        throw FileError(where(line) + ": the record judges episode dataset " + dataset + ", but " + options.episodes +
                        " is dataset " + fingerprint + " (give another --out)");
      }
    };
    const auto check_pair = [&](int64_t a, int64_t b, int line) {
      if (order.model && entry_of_id.count(a) && entry_of_id.count(b) && a != b) {
        // The selector's pairs of an earlier run: any two episodes, each in one pair.
        if (PairOf(a) == kNoPair && PairOf(b) == kNoPair) {
          AddPair(entry_of_id.at(a), entry_of_id.at(b));
          return;
        }
        throw FileError(where(line) + ": episodes " + std::to_string(a) + " and " + std::to_string(b) +
                        ": an episode of them is in the pair of another record (each episode is in one pair)");
      }
      if (!entry_of_id.count(a) || !entry_of_id.count(b) || PairOf(a) != PairOf(b) || PairOf(a) == kNoPair) {
        throw FileError(where(line) + ": episodes " + std::to_string(a) + " and " + std::to_string(b) +
                        " are not a pair of " + options.episodes + " (pairs are its episodes 2k and 2k+1)");
      }
    };
    const auto check_episode = [&](int64_t id, int line) {
      if (!entry_of_id.count(id)) {
        throw FileError(where(line) + ": episode " + std::to_string(id) + " is not in " + options.episodes);
      }
    };
    std::vector<std::pair<int, Answer>> by_line;
    for (auto& r : file.agent) {
      CheckCriterion(r.criterion, where(r.line));
      check_episode(r.episode, r.line);
      const Entry& entry = entries[entry_of_id.at(r.episode)];
      if (static_cast<int>(r.agents.size()) != entry.pursuers) {
        throw FileError(where(r.line) + ": " + std::to_string(r.agents.size()) + " pursuers; episode " +
                        std::to_string(r.episode) + " has " + std::to_string(entry.pursuers));
      }
      by_line.push_back({r.line, {ItemOf(r.episode), std::move(r), ""}});
    }
    for (auto& r : file.team) {
      CheckCriterion(r.criterion, where(r.line));
      check_dataset(r.dataset, r.line);
      check_pair(r.better, r.worse, r.line);
      by_line.push_back({r.line, {ItemOf(r.better), std::move(r), ""}});
    }
    for (auto& r : file.skipped) {
      CheckCriterion(r.criterion, where(r.line));
      check_dataset(r.dataset, r.line);
      if (team) {
        check_pair(r.episodes[0], r.episodes[1], r.line);
      } else {
        check_episode(r.episodes[0], r.line);
      }
      by_line.push_back({r.line, {ItemOf(r.episodes[0]), std::move(r), ""}});
    }
    std::sort(by_line.begin(), by_line.end(), [](const auto& x, const auto& y) { return x.first < y.first; });
    for (auto& [line, answer] : by_line) AddAnswer(std::move(answer));
  }

  // Caller holds `mutex` (or is the constructor).
  void AddAnswer(Answer answer) {
    answer_of_item[answer.item] = answers.size();
    answers.push_back(std::move(answer));
  }

  void CheckCriterion(const std::string& name, const std::string& where) const {
    if (name != Criterion()) {
      throw FileError(where + ": the record is for criterion '" + name + "'; this server labels '" + Criterion() +
                      "' (give another --out)");
    }
  }

  // Team level: the item of the pair episode `id` is in (kNoPair: none).
  std::size_t NumPairs() const { return pairs.size(); }
  std::size_t PairOf(int64_t id) const {
    const auto it = entry_of_id.find(id);
    return it == entry_of_id.end() ? kNoPair : pair_of[it->second];
  }
  // What the pairs are, for messages.
  std::string PairsText() const {
    return order.model ? "pairs are those GET /api/episodes lists" : "pairs are the file's episodes 2k and 2k+1";
  }

  // What one tab labels at a time: an episode (its position) or, at team level, a pair.
  std::size_t ItemOf(int64_t id) const { return team ? PairOf(id) : entry_of_id.at(id); }
  std::string ItemName(std::size_t item) const {
    return team ? "the pair of episodes " + std::to_string(entries[pairs[item].first].id) + " and " +
                      std::to_string(entries[pairs[item].second].id)
                : "episode " + std::to_string(entries[item].id);
  }
  // Caller holds `mutex`. The record that answers `item`, or null.
  const Answer* AnswerOf(std::size_t item) const {
    const auto it = answer_of_item.find(item);
    return it == answer_of_item.end() ? nullptr : &answers[it->second];
  }
  bool Answered(std::size_t item) const { return AnswerOf(item) != nullptr; }
  std::size_t NumItems() const { return team ? NumPairs() : entries.size(); }

  // Caller holds `mutex`. The unanswered items (episode positions, or pairs at team level) in the
  // order they are served: the page shows the first that no other tab is labelling. File order,
  // or the uncertainty order's ranking; this is the one place the order is decided.
  std::vector<std::size_t> Queue() const {
    std::vector<std::size_t> queue;
    const auto serve = [&](std::size_t item) {
      if (!Answered(item)) queue.push_back(item);
    };
    if (ranked.empty()) {
      for (std::size_t item = 0; item < NumItems(); ++item) serve(item);
    } else {
      for (const std::size_t item : ranked) serve(item);
    }
    return queue;
  }

  // Caller holds `mutex`. Whether a tab other than `tab` holds a live claim on `item`.
  bool TakenByAnotherTab(std::size_t item, const std::string& tab) const {
    const auto now = std::chrono::steady_clock::now();
    return std::any_of(claims.begin(), claims.end(), [&](const auto& claim) {
      return claim.first != tab && claim.second.item == item && now - claim.second.renewed < kClaimLease;
    });
  }

  // Caller holds `mutex`. Refuses a save of `item` that another tab is labelling or that is
  // labelled already: the person is told, and nothing that is saved changes.
  void CheckUnlabelledAndFree(std::size_t item, const std::string& tab) const {
    if (const Answer* answer = AnswerOf(item)) {
      throw RequestError{409, ItemName(item) + (answer->Skip() ? " is skipped already" : " is labelled already") +
                                  "; this label is not saved"};
    }
    if (TakenByAnotherTab(item, tab)) {
      throw RequestError{409, ItemName(item) + " is being labelled in another tab; this label is not saved"};
    }
  }

  // A tab claims what it shows; another tab is then shown something else.
  ordered_json ClaimItem(const std::string& tab, const json& body) {
    CheckKeys(body, {"episode"});
    if (tab.empty()) throw RequestError{400, std::string("a claim needs the ") + kTabHeader + " header naming the tab"};
    const int64_t id = EntryOf(IntegerField(Field(body, "episode"), "episode")).id;
    const std::size_t item = ItemOf(id);
    if (item >= NumItems()) throw RequestError{400, "episode " + std::to_string(id) + " is in no pair of this server"};
    std::lock_guard lock(mutex);
    if (TakenByAnotherTab(item, tab)) {
      throw RequestError{409, ItemName(item) + " is being labelled in another tab"};
    }
    claims[tab] = {item, std::chrono::steady_clock::now()};
    return {{"claimed", ItemName(item)}};
  }

  const Entry& EntryOf(int64_t id) const {
    const auto it = entry_of_id.find(id);
    if (it == entry_of_id.end()) {
      throw RequestError{404, "episode " + std::to_string(id) + " is not in " + options.episodes + " (" +
                                  std::to_string(entries.size()) + " episodes, ids " + std::to_string(entries.front().id) +
                                  ".." + std::to_string(entries.back().id) + ")"};
    }
    return entries[it->second];
  }

  // Which of the pair the suggestion prefers (the higher team share), if any.
  std::optional<int64_t> SuggestedBetter(std::size_t pair) const {
    const Entry& a = entries[pairs[pair].first];
    const Entry& b = entries[pairs[pair].second];
    if (!a.suggestion || !b.suggestion || a.suggestion->TeamShare() == b.suggestion->TeamShare()) return std::nullopt;
    return a.suggestion->TeamShare() > b.suggestion->TeamShare() ? a.id : b.id;
  }

  // Caller holds `mutex`.
  ordered_json Progress() const {
    std::size_t labelled = 0, skipped = 0, compared = 0, agreeing = 0;
    for (const Answer& answer : answers) {
      if (answer.Skip()) {
        ++skipped;
        continue;
      }
      ++labelled;
      if (const auto* r = std::get_if<TeamLabelRecord>(&answer.record)) {
        if (const auto better = SuggestedBetter(answer.item)) {
          ++compared;
          agreeing += *better == r->better;
        }
      } else if (const auto& suggestion = entries[answer.item].suggestion) {
        const auto& r = std::get<LabelRecord>(answer.record);
        for (std::size_t i = 0; i < r.agents.size(); ++i) {
          ++compared;
          agreeing += r.agents[i].verdict == suggestion->agents[i].verdict;
        }
      }
    }
    ordered_json p;
    p["labelled"] = labelled;  // answered with a verdict (a choice at team level)
    p["skipped"] = skipped;
    p["total"] = NumItems();
    p["compared"] = compared;  // agents (agent level) or pairs (team level) with a suggestion
    p["agreeing"] = agreeing;
    return p;
  }

  // Caller holds `mutex`. The model that ranks the queue: `labels` is null for --model.
  ordered_json ModelStatus() const {
    ordered_json m;
    m["file"] = ModelFile();
    m["generation"] = generation;
    m["labels"] = generation == 0 ? json(nullptr) : json(fitted_on);
    m["refit_every"] = order.refit_every;
    m["refitting"] = refitting;
    m["last_refit"] = last_refit;
    return m;
  }

  // Caller holds `mutex`.
  std::string ModelFile() const { return generation == 0 ? order.model_path : RefitModelPath(options.out); }

  ordered_json Session() const {
    ordered_json s;
    s["criterion"] = Criterion();
    s["description"] = description;
    s["level"] = ToString(options.level);
    s["annotator"] = options.annotator;
    s["source"] = Source();
    s["suggest"] = suggest ? json(suggest->ComponentName()) : json(nullptr);
    const auto shapes = [](const Scene& list) {
      ordered_json out = ordered_json::array();
      for (const SceneShape& shape : list) out.push_back(shape.ToJson());
      return out;
    };
    s["scene"] = shapes(scene);
    s["overlay"] = shapes(overlay);
    s["episodes_file"] = options.episodes;
    s["out"] = options.out;
    return s;
  }

  ordered_json EpisodeList(const std::string& tab) const {
    std::lock_guard lock(mutex);
    ordered_json list;
    list["progress"] = Progress();
    // What an answer was: null (none yet), "verdicts" ("choice" at team level), or a skip's reason.
    const auto answered_as = [&](std::size_t item) -> json {
      const Answer* answer = AnswerOf(item);
      if (!answer) return nullptr;
      if (const SkipRecord* skip = answer->Skip()) return ToString(skip->reason);
      return team ? "choice" : "verdicts";
    };
    if (team) {
      list["pairs"] = ordered_json::array();
      for (std::size_t k = 0; k < NumPairs(); ++k) {
        const Answer* answer = AnswerOf(k);
        const auto* label = answer ? std::get_if<TeamLabelRecord>(&answer->record) : nullptr;
        list["pairs"].push_back({{"pair", k},
                                 {"a", entries[pairs[k].first].id},
                                 {"b", entries[pairs[k].second].id},
                                 {"labelled", answer != nullptr},
                                 {"answer", answered_as(k)},
                                 {"better", label ? json(label->better) : json(nullptr)},
                                 {"taken", TakenByAnotherTab(k, tab)}});
      }
    } else {
      list["episodes"] = ordered_json::array();
      for (const Entry& e : entries) {
        const auto item = static_cast<std::size_t>(e.index);
        list["episodes"].push_back({{"id", e.id},
                                    {"index", e.index},
                                    {"length", e.length},
                                    {"outcome", ToString(e.outcome)},
                                    {"pursuers", e.pursuers},
                                    {"labelled", Answered(item)},
                                    {"answer", answered_as(item)},
                                    {"taken", TakenByAnotherTab(item, tab)}});
      }
    }
    // Positions in the list above, in the order the server serves them.
    list["queue"] = Queue();
    if (order.model) list["model"] = ModelStatus();
    return list;
  }

  // One episode as the page draws it: positions to 0.1 m and headings to 0.001 rad keep a
  // 300-step, 10-boat episode near 60 kB.
  ordered_json EpisodeJson(int64_t id) const {
    const Entry& entry = EntryOf(id);
    EpisodeRecord r;
    {
      std::lock_guard lock(reader_mutex);
      r = reader.Read(entry.index);
    }
    ordered_json e;
    e["id"] = r.id;
    e["index"] = entry.index;
    e["length"] = r.length;
    e["outcome"] = ToString(r.outcome);
    e["num_learning"] = r.num_learning;
    e["num_agents"] = r.num_agents;
    std::vector<double> x(r.x.size()), y(r.y.size());
    for (std::size_t k = 0; k < r.x.size(); ++k) {
      x[k] = Rounded(r.x[k], 0.1);
      y[k] = Rounded(r.y[k], 0.1);
    }
    e["x"] = x;  // [length + 1][num_agents], row-major
    e["y"] = y;
    // A game that declares a heading (state field "theta", rad) has it drawn beside each agent.
    if (const int heading = r.FieldIndex("theta"); heading >= 0) {
      std::vector<double> theta(r.x.size());
      for (std::size_t k = 0; k < theta.size(); ++k) theta[k] = Rounded(r.field_values[heading][k], 0.001);
      e["theta"] = theta;
    }
    e["alive"] = r.alive;
    e["events"] = ordered_json::array();
    for (const Event& ev : r.events) {
      e["events"].push_back({{"type", r.KindName(ev)}, {"step", ev.step}, {"agent", ev.agent}, {"others", ev.others}});
    }
    e["suggestion"] = entry.suggestion ? json::parse(ToJsonLine(*entry.suggestion)) : json(nullptr);
    std::lock_guard lock(mutex);
    if (team) e["pair"] = PairOf(id) == kNoPair ? json(nullptr) : json(PairOf(id));
    // The record that answers it: verdicts, a choice, or a skip.
    const Answer* answer = AnswerOf(ItemOf(id));
    e["label"] = answer ? json::parse(answer->Line()) : json(nullptr);
    return e;
  }

  void CheckRequestCriterion(const json& body) const {
    const json& value = Field(body, "criterion");
    if (!value.is_string() || value.get<std::string>() != Criterion()) {
      throw RequestError{400, "criterion " + value.dump() + " is not this server's; it labels '" + Criterion() + "'"};
    }
  }

  // The person's optional note, kept in the record.
  static std::string CommentOf(const json& body) {
    const auto it = body.find("comment");
    if (it == body.end()) return {};
    if (!it->is_string()) throw RequestError{400, "'comment' is " + it->dump() + "; expected a string"};
    const std::string comment = it->get<std::string>();
    if (comment.size() > kMaxCommentBytes) {
      throw RequestError{400, "'comment' has " + std::to_string(comment.size()) + " bytes; at most " +
                                  std::to_string(kMaxCommentBytes) + " are kept"};
    }
    return comment;
  }

  // The skip of a body that has one ("skip": "cant_tell", or at team level also "about_the_same").
  SkipRecord SkipOf(const json& body, std::vector<int64_t> episodes) const {
    const json& value = body.at("skip");
    SkipRecord skip;
    if (value == "cant_tell") {
      skip.reason = SkipReason::kCantTell;
    } else if (value == "about_the_same" && team) {
      skip.reason = SkipReason::kAboutTheSame;
    } else {
      throw RequestError{400, "skip " + value.dump() + " is not one of " +
                                  (team ? "cant_tell, about_the_same" : "cant_tell")};
    }
    skip.episodes = std::move(episodes);
    skip.criterion = Criterion();
    skip.source = Source();
    skip.dataset = fingerprint;
    skip.comment = CommentOf(body);
    return skip;
  }

  // Writes the answer to `item` (synced before this returns) unless the item is answered or
  // another tab labels it; answers the record written and the progress.
  ordered_json Save(const std::string& tab, Answer answer) {
    const std::string line = answer.Line();
    const bool verdicts = std::holds_alternative<LabelRecord>(answer.record);
    std::lock_guard lock(mutex);
    CheckUnlabelledAndFree(answer.item, tab);
    journal.Append(line);
    answer.tab = tab;
    AddAnswer(std::move(answer));
    claims.erase(tab);
    if (verdicts && order.refit_every > 0) {
      ++verdicts_since_refit;
      refit_due.notify_one();
    }
    return {{"record", json::parse(line)}, {"progress", Progress()}};
  }

  ordered_json SubmitAgentLevel(const std::string& tab, const json& body) {
    CheckKeys(body, {"episode", "criterion", "agents", "skip", "comment"});
    CheckRequestCriterion(body);
    const Entry& entry = EntryOf(IntegerField(Field(body, "episode"), "episode"));
    if (body.contains("skip")) {
      if (body.contains("agents")) throw RequestError{400, "give either 'agents' (the verdicts) or 'skip', not both"};
      return Save(tab, {ItemOf(entry.id), SkipOf(body, {entry.id}), ""});
    }
    if (!body.contains("agents")) throw RequestError{400, "the body has no 'agents' (the verdicts) or 'skip'"};
    const json& agents = body.at("agents");
    if (!agents.is_array()) throw RequestError{400, "'agents' is " + agents.dump() + "; expected an array"};
    std::vector<std::optional<Verdict>> verdicts(entry.pursuers);
    for (const json& item : agents) {
      if (!item.is_object()) throw RequestError{400, "agents entry " + item.dump() + " is not an object"};
      CheckKeys(item, {"agent", "verdict"});
      const int64_t agent = IntegerField(Field(item, "agent"), "agent");
      if (agent < 0 || agent >= entry.pursuers) {
        throw RequestError{400, "agent " + std::to_string(agent) + " is out of range; episode " +
                                    std::to_string(entry.id) + " has pursuers 0.." + std::to_string(entry.pursuers - 1)};
      }
      const json& verdict = Field(item, "verdict");
      if (!verdict.is_string() || (verdict != "good" && verdict != "poor")) {
        throw RequestError{400, "agent " + std::to_string(agent) + ": verdict " + verdict.dump() +
                                    " is not one of good, poor"};
      }
      if (verdicts[agent]) throw RequestError{400, "agent " + std::to_string(agent) + " is given twice"};
      verdicts[agent] = verdict == "good" ? Verdict::kGood : Verdict::kPoor;
    }
    std::string missing;
    for (int i = 0; i < entry.pursuers; ++i) {
      if (!verdicts[i]) missing += (missing.empty() ? "" : ", ") + std::to_string(i);
    }
    if (!missing.empty()) throw RequestError{400, "pursuers " + missing + " have no verdict; label every pursuer"};

    LabelRecord record;
    record.episode = entry.id;
    record.criterion = Criterion();
    record.source = Source();
    record.dataset = fingerprint;
    for (const auto& v : verdicts) record.agents.push_back({*v, {}});
    record.comment = CommentOf(body);
    return Save(tab, {ItemOf(entry.id), std::move(record), ""});
  }

  ordered_json SubmitTeamLevel(const std::string& tab, const json& body) {
    CheckKeys(body, {"criterion", "better", "worse", "episodes", "skip", "comment"});
    CheckRequestCriterion(body);
    const bool skip = body.contains("skip");
    if (skip && (body.contains("better") || body.contains("worse"))) {
      throw RequestError{400, "give either 'better' and 'worse' (a choice) or 'episodes' and 'skip', not both"};
    }
    if (!skip && body.contains("episodes")) throw RequestError{400, "'episodes' comes with 'skip'; a choice names 'better' and 'worse'"};
    int64_t first = 0, second = 0;
    if (skip) {
      const json& pair = Field(body, "episodes");
      if (!pair.is_array() || pair.size() != 2) {
        throw RequestError{400, "'episodes' is " + pair.dump() + "; expected the two episode ids of the pair"};
      }
      first = EntryOf(IntegerField(pair[0], "episodes[0]")).id;
      second = EntryOf(IntegerField(pair[1], "episodes[1]")).id;
    } else {
      first = EntryOf(IntegerField(Field(body, "better"), "better")).id;
      second = EntryOf(IntegerField(Field(body, "worse"), "worse")).id;
    }
    if (PairOf(first) != PairOf(second) || first == second || PairOf(first) >= NumPairs()) {
      throw RequestError{400, "episodes " + std::to_string(first) + " and " + std::to_string(second) +
                                  " are not a pair of this server (" + PairsText() + ")"};
    }
    if (skip) return Save(tab, {PairOf(first), SkipOf(body, {first, second}), ""});
    TeamLabelRecord record;
    record.better = first;
    record.worse = second;
    record.criterion = Criterion();
    record.source = Source();
    record.dataset = fingerprint;
    record.comment = CommentOf(body);
    return Save(tab, {PairOf(first), std::move(record), ""});
  }

  ordered_json Undo(const std::string& tab) {
    std::lock_guard lock(mutex);
    if (answers.empty()) throw RequestError{409, "nothing to undo: no records yet"};
    const Answer& last = answers.back();
    if (!last.tab.empty() && last.tab != tab) {
      throw RequestError{409, "the last record (" + ItemName(last.item) +
                                  ") was saved in another tab; it is undone only there"};
    }
    journal.RemoveLast();
    const ordered_json undone = json::parse(last.Line());
    answer_of_item.erase(last.item);
    answers.pop_back();
    return {{"undone", undone}, {"progress", Progress()}};
  }

  // The query string (?token=, how the page is opened) counts for reading only: a URL is kept in
  // histories and logs, and a link is all another site needs to make a browser send one.
  bool Authorised(const httplib::Request& request) const {
    if (options.token.empty()) return true;
    if (request.has_header(kTokenHeader)) return SameToken(request.get_header_value(kTokenHeader), options.token);
    if (request.method == "GET" && request.has_param("token")) {
      return SameToken(request.get_param_value("token"), options.token);
    }
    return SameToken(CookieValue(request, kTokenCookie), options.token);
  }

  // Anything that writes must come from this server's own page. A browser names the page that
  // sends a request (Origin, and Sec-Fetch-Site in current browsers); a script sends neither.
  // Returns the refusal, or "" when the request may write.
  std::string ForeignOrigin(const httplib::Request& request) const {
    const std::string site = request.get_header_value("Sec-Fetch-Site");
    if (!site.empty() && site != "same-origin" && site != "none") {
      return "a request from another site (Sec-Fetch-Site: " + site + ") may not write; label on this server's page";
    }
    if (!request.has_header("Origin")) return "";
    const std::string origin = request.get_header_value("Origin");
    const std::string own = "http://" + request.get_header_value("Host");
    if (origin == own) return "";
    return "Origin '" + origin + "' is not this server's (" + own + "); label on this server's page";
  }

  // Without a token the server is reachable from this machine only; a page of another site could
  // still reach it through a name that resolves to 127.0.0.1 (DNS rebinding), so the Host header
  // must name the loopback address.
  bool HostAllowed(const httplib::Request& request) const {
    if (!options.token.empty()) return true;
    std::string host = request.get_header_value("Host");
    const std::size_t colon = host.rfind(':');
    if (colon != std::string::npos && host.find(']', colon) == std::string::npos) host.resize(colon);
    if (host.size() > 2 && host.front() == '[' && host.back() == ']') host = host.substr(1, host.size() - 2);
    return IsLoopback(host);
  }

  // cpp-httplib compresses "application/json" and "text/..." with brotli when the browser accepts
  // it, at brotli's slowest setting: 0.4 s for one 300-step episode, twice the whole budget of
  // "next". A type with a parameter is not on its list, and loopback needs no compression.
  static constexpr const char* kJsonType = "application/json; charset=utf-8";

  static void Reply(httplib::Response& response, int status, const ordered_json& body) {
    response.status = status;
    response.set_header("Cache-Control", "no-store");
    // A message may quote the request's bytes (its path), which need not be UTF-8.
    response.set_content(body.dump(-1, ' ', false, json::error_handler_t::replace), kJsonType);
  }

  static void ReplyError(httplib::Response& response, int status, const std::string& message) {
    Reply(response, status, {{"error", message}});
  }

  template <typename Body>
  static httplib::Server::Handler Api(Body body) {
    return [body](const httplib::Request& request, httplib::Response& response) {
      try {
        Reply(response, 200, body(request));
      } catch (const RequestError& e) {
        ReplyError(response, e.status, e.message);
      }
    };
  }

  // The body, whatever its transfer encoding, up to max_body_bytes: cpp-httplib refuses a longer
  // body that states its Content-Length, but would read a chunked one into memory whole. The
  // rest of a longer one is read and dropped, so that the connection stays in step.
  std::string ReadBody(const httplib::ContentReader& read, const httplib::Response& response) const {
    std::string body;
    bool too_large = false;
    const bool whole = read([&](const char* data, std::size_t size) {
      too_large = too_large || body.size() + size > options.max_body_bytes;
      if (!too_large) body.append(data, size);
      return true;
    });
    if (too_large || response.status == 413) {
      throw RequestError{413, "the request body is larger than " + std::to_string(options.max_body_bytes) + " bytes"};
    }
    if (!whole) throw RequestError{400, "the request body was cut short or is not well chunked"};
    return body;
  }

  // A POST handler: `body(tab, parsed body)` answers.
  template <typename Body>
  httplib::Server::HandlerWithContentReader PostApi(Body body) {
    return [this, body](const httplib::Request& request, httplib::Response& response,
                        const httplib::ContentReader& read) {
      try {
        const std::string text = ReadBody(read, response);
        Reply(response, 200, body(TabOf(request), text));
      } catch (const RequestError& e) {
        ReplyError(response, e.status, e.message);
      }
    };
  }

  void Routes() {
    http.new_task_queue = [threads = options.threads] { return new httplib::ThreadPool(threads); };
    http.set_payload_max_length(options.max_body_bytes);
    // Debian's cpp-httplib listens with a queue of 5 connections (CPPHTTPLIB_LISTEN_BACKLOG, fixed
    // when the library was built): in a burst, connections beyond it time out. Bind() listens
    // again on this socket with the system's largest queue.
    http.set_socket_options([this](socket_t socket) {
      // Not cpp-httplib's default, SO_REUSEPORT, with which a second server on the port starts
      // and takes every other request; SO_REUSEADDR only lets a restart bind while the last
      // one's connections linger.
      const int yes = 1;
      ::setsockopt(socket, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof(yes));
      listen_socket = socket;
    });
    http.set_pre_routing_handler([this](const httplib::Request& request, httplib::Response& response) {
      if (!HostAllowed(request)) {
        ReplyError(response, 403, "Host '" + request.get_header_value("Host") +
                                      "' is not a loopback address; open the page at " + Url());
        return httplib::Server::HandlerResponse::Handled;
      }
      if (!Authorised(request)) {
        ReplyError(response, 401,
                   request.method != "GET" && request.has_param("token")
                       ? std::string("a token in the query string does not allow a ") + request.method +
                             "; send the " + kTokenHeader + " header (the page sends its cookie)"
                       : "missing or wrong token; open the page at http://<host>:" + std::to_string(port) +
                             "/?token=<token> or send the " + kTokenHeader + " header");
        return httplib::Server::HandlerResponse::Handled;
      }
      if (request.method != "GET") {
        if (const std::string refusal = ForeignOrigin(request); !refusal.empty()) {
          ReplyError(response, 403, refusal);
          return httplib::Server::HandlerResponse::Handled;
        }
      }
      if (request.method == "POST" && request.get_header_value("Content-Type").rfind("application/json", 0) != 0) {
        // A page of another site cannot send this content type without the browser asking first.
        ReplyError(response, 415, "Content-Type '" + request.get_header_value("Content-Type") +
                                      "' is not application/json");
        return httplib::Server::HandlerResponse::Handled;
      }
      return httplib::Server::HandlerResponse::Unhandled;
    });
    // httplib answers oversized bodies (413) and unknown paths (404) itself, with no body.
    http.set_error_handler([this](const httplib::Request& request, httplib::Response& response) {
      if (!response.body.empty()) return;
      if (response.status == 413) {
        ReplyError(response, 413, "the request body is larger than " + std::to_string(options.max_body_bytes) + " bytes");
      } else if (response.status == 404) {
        ReplyError(response, 404, "no such resource: " + request.method + " " + request.path);
      } else {
        ReplyError(response, response.status, "the request was refused (HTTP " + std::to_string(response.status) + ")");
      }
    });
    http.set_exception_handler([](const httplib::Request&, httplib::Response& response, std::exception_ptr error) {
      try {
        std::rethrow_exception(error);
      } catch (const std::exception& e) {
        Log().error("label-server: {}", e.what());
        ReplyError(response, 500, e.what());
      }
    });

    auto page = [this](const std::string& path, const char* content, const char* type) {
      http.Get(path, [this, content, type](const httplib::Request& request, httplib::Response& response) {
        if (!options.token.empty() && request.has_param("token")) {
          // The page's own requests (script, style, API) then carry the token without showing it.
          response.set_header("Set-Cookie", std::string(kTokenCookie) + "=" + options.token +
                                                "; Path=/; HttpOnly; SameSite=Strict");
        }
        response.set_header("Content-Security-Policy",
                            "default-src 'self'; img-src 'self' data:; object-src 'none'; frame-ancestors 'none'");
        response.set_header("Cache-Control", "no-store");
        response.set_content(content, type);
      });
    };
    page("/", kLabelPageHtml, "text/html; charset=utf-8");
    page("/label.js", kLabelPageScript, "application/javascript; charset=utf-8");  // not compressed, as kJsonType
    page("/label.css", kLabelPageStyle, "text/css; charset=utf-8");

    http.Get("/api/session", Api([this](const httplib::Request&) { return Session(); }));
    http.Get("/api/episodes", Api([this](const httplib::Request& request) { return EpisodeList(TabOf(request)); }));
    http.Get(R"(/api/episodes/(-?\d{1,18}))", Api([this](const httplib::Request& request) {
               return EpisodeJson(std::stoll(request.matches[1].str()));
             }));
    http.Get(R"(/api/episodes/(.*))", Api([](const httplib::Request& request) -> ordered_json {
               throw RequestError{400, "episode '" + request.matches[1].str() + "' is not an episode id (an integer)"};
             }));
    http.Post("/api/labels", PostApi([this](const std::string& tab, const std::string& text) {
                const json body = ParseBody(text);
                return team ? SubmitTeamLevel(tab, body) : SubmitAgentLevel(tab, body);
              }));
    http.Post("/api/undo", PostApi([this](const std::string& tab, const std::string& text) {
                if (!text.empty()) CheckKeys(ParseBody(text), {});
                return Undo(tab);
              }));
    http.Post("/api/claim", PostApi([this](const std::string& tab, const std::string& text) {
                return ClaimItem(tab, ParseBody(text));
              }));
  }

  std::string Url() const {
    const std::string host = options.bind.find(':') != std::string::npos ? "[" + options.bind + "]" : options.bind;
    return "http://" + host + ":" + std::to_string(port) + "/" + (options.token.empty() ? "" : "?token=" + options.token);
  }
};

std::string RefitModelPath(const std::string& out) {
  return std::filesystem::path(out).replace_extension(".model.h5").string();
}

LabelServer::LabelServer(LabelServerOptions options, std::shared_ptr<const Evaluator> criterion,
                         std::shared_ptr<const Evaluator> suggest, UncertaintyOrder order)
    : impl_([&] {
        // Checked before anything is opened, so that bad options never touch the label file.
        std::string error;
        if (!options.IsValid(&error)) throw ConfigError("label-server: " + error);
        if (!criterion) throw ConfigError("label-server: no criterion given");
        if (order.refit_every < 0 || (order.refit_every > 0 && !order.model)) {
          throw ConfigError("label-server: refit_every is " + std::to_string(order.refit_every) +
                            "; expected a number of labels with a model to refit, or 0 for never");
        }
        std::optional<ScoredPool> pool;
        if (order.model) {
          if (options.level == FeedbackLevel::kTeam && order.refit_every > 0) {
            throw ConfigError("label-server: --refit-every refits at agent level only; a team-level server ranks its "
                              "pairs once, at start");
          }
          if (!order.selector) throw ConfigError("label-server: an uncertainty order needs a query selector");
          if (order.refit_every > 0) {
            const std::string refitted = RefitModelPath(options.out);
            try {
              CheckOutputFile(refitted, FileKind::kModel,
                              {{"--episodes", options.episodes}, {"--model", order.model_path}, {"--out", options.out}});
            } catch (const ConfigError& e) {
              throw ConfigError("label-server: --refit-every writes " + refitted + " (beside --out): " + e.what());
            }
          }
          pool = ScorePool(options.episodes, order);
          pool->selection.level = options.level;
          // Select() checks its input; a batch of one makes its refusals (an ensemble too small for
          // the selector) here, before the label file is opened, at no cost.
          if (!pool->selection.episodes.empty()) {
            try {
              order.selector->Select(pool->selection, 1, order.seed);
            } catch (const ConfigError& e) {
              throw ConfigError("label-server: --model " + order.model_path + ": " + e.what());
            }
          }
        }
        return std::make_unique<Impl>(std::move(options), std::move(criterion), std::move(suggest), std::move(order),
                                      std::move(pool));
      }()) {}

LabelServer::~LabelServer() = default;

int LabelServer::Bind() {
  const auto& o = impl_->options;
  errno = 0;
  const int port = o.port == 0 ? impl_->http.bind_to_any_port(o.bind) : (impl_->http.bind_to_port(o.bind, o.port) ? o.port : -1);
  if (port < 0) {
    const int error = errno;
    const std::string where = "label-server: cannot listen on " + o.bind + ":" + std::to_string(o.port);
    if (error == EADDRINUSE) {
      throw ConfigError(where + ": the port is in use (by another label-server or another program); give another --port "
                                "(0 picks a free one)");
    }
    throw ConfigError(where + " (" + (error != 0 ? std::strerror(error) : "not an address of this machine") +
                      "); give another --port or --bind");
  }
  if (::listen(impl_->listen_socket, SOMAXCONN) != 0) {
    throw ConfigError("label-server: cannot listen on " + o.bind + ":" + std::to_string(port));
  }
  impl_->port = port;
  return port;
}

void LabelServer::Serve() {
  if (impl_->port < 0) throw Error("label-server: Serve() before Bind()");
  impl_->http.listen_after_bind();
  impl_->listen_socket = -1;
}

// Shutting the listening socket down ends Serve() whether or not it has started listening
// (cpp-httplib's stop() does nothing before then, so a signal right after Bind() would be lost).
void LabelServer::Stop() {
  const int socket = impl_->listen_socket.exchange(-1);
  if (socket >= 0) ::shutdown(socket, SHUT_RDWR);
}

std::string LabelServer::Answer(const std::string& request) { return impl_->http.Answer(request); }

int LabelServer::Port() const { return impl_->port; }

std::string LabelServer::Url() const { return impl_->Url(); }

std::string LabelServer::Summary() const {
  std::lock_guard lock(impl_->mutex);
  const auto progress = impl_->Progress();
  const std::string skipped = progress["skipped"] == 0 ? "" : ", " + progress["skipped"].dump() + " skipped";
  const UncertaintyOrder& order = impl_->order;
  std::string served;
  if (order.model) {
    served = ", served by " + order.selector->ComponentName() + " on " + impl_->ModelFile() + " (generation " +
             std::to_string(impl_->generation) +
             (impl_->generation == 0 ? "" : ", fitted on " + std::to_string(impl_->fitted_on) + " labels") + ")" +
             (order.refit_every > 0 ? ", refitted every " + std::to_string(order.refit_every) + " labels" : "");
  }
  return impl_->Criterion() + ", " + ToString(impl_->options.level) + " level: " + progress["labelled"].dump() + " of " +
         progress["total"].dump() + (impl_->team ? " pairs" : " episodes") + " labelled" + skipped + ", writing " +
         impl_->options.out + served;
}

}  // namespace prefmarl::cli
