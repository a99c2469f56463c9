// The labelling server under load: how long the API takes to hand out the longest episode of a
// file (the server's share of "next" on the page; the page's own share, drawing included, is
// measured in a browser by measure_page.mjs), and N requests sent all at once from N client
// threads (episodes, the list, and submits of distinct episodes), counting every answer that is
// not a success.
//
//   bench_label_server --episodes FILE.h5 [--requests 1000] [--repeats 20] [--criterion in_circle]
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <latch>
#include <string>
#include <thread>
#include <vector>

#include <httplib.h>
#include <nlohmann/json.hpp>

#include "label_server.hpp"
#include "prefmarl/core/episode_io.hpp"
#include "prefmarl/core/plugin_loader.hpp"

namespace {

using Clock = std::chrono::steady_clock;

double Milliseconds(Clock::duration d) { return std::chrono::duration<double, std::milli>(d).count(); }

int Usage(const char* problem) {
  std::fprintf(stderr, "bench_label_server: %s\nusage: bench_label_server --episodes FILE.h5 [--requests N] "
                       "[--repeats R] [--criterion NAME]\n", problem);
  return 1;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace prefmarl;
  std::string episodes, criterion = "in_circle";
  int requests = 1000, repeats = 20;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (i + 1 >= argc) return Usage(("missing value after " + arg).c_str());
    if (arg == "--episodes") episodes = argv[++i];
    else if (arg == "--requests") requests = std::atoi(argv[++i]);
    else if (arg == "--repeats") repeats = std::atoi(argv[++i]);
    else if (arg == "--criterion") criterion = argv[++i];
    else return Usage(("unknown option " + arg).c_str());
  }
  if (episodes.empty()) return Usage("--episodes is required");
  if (requests < 1 || repeats < 1) return Usage("--requests and --repeats must be >= 1");
  try {
    // The longest episode: the one "next" is slowest to show.
    const EpisodeReader reader(episodes);
    int64_t longest = 0;
    for (int64_t i = 1; i < reader.NumEpisodes(); ++i) {
      if (reader.Lengths()[i] > reader.Lengths()[longest]) longest = i;
    }
    const EpisodeRecord sample = reader.Read(longest);

    cli::LabelServerOptions options;
    options.episodes = episodes;
    options.out = (std::filesystem::temp_directory_path() / ("bench_label_server_" + std::to_string(::getpid()) + ".jsonl")).string();
    options.port = 0;
    const auto evaluator = LoadedRegistry().Create<Evaluator>(criterion);
    cli::LabelServer server(options, evaluator, evaluator);
    server.Bind();
    std::thread serving([&] { server.Serve(); });
    const std::string path = "/api/episodes/" + std::to_string(sample.id);

    std::vector<double> fetch_ms;
    std::size_t bytes = 0;
    {
      httplib::Client client("127.0.0.1", server.Port());
      for (int k = 0; k < repeats; ++k) {
        const auto start = Clock::now();
        const auto r = client.Get(path.c_str());
        if (!r || r->status != 200) throw std::runtime_error("GET " + path + " failed");
        if (nlohmann::json::parse(r->body).is_discarded()) throw std::runtime_error("GET " + path + ": no JSON");
        fetch_ms.push_back(Milliseconds(Clock::now() - start));
        bytes = r->body.size();
      }
    }
    std::sort(fetch_ms.begin(), fetch_ms.end());

    // Every tenth request submits a distinct episode, while the file has unlabelled ones.
    const int submits = static_cast<int>(std::min<int64_t>(requests / 10, reader.NumEpisodes()));
    std::vector<int> status(requests, 0);
    std::vector<double> latency(requests, 0.0);
    std::latch ready(requests + 1);
    std::vector<std::thread> clients;
    clients.reserve(requests);
    for (int k = 0; k < requests; ++k) {
      clients.emplace_back([&, k] {
        httplib::Client client("127.0.0.1", server.Port());
        client.set_connection_timeout(60);
        client.set_read_timeout(60);
        ready.arrive_and_wait();
        const auto start = Clock::now();
        auto send = [&]() -> httplib::Result {
          if (k % 10 == 0 && k / 10 < submits) {
            nlohmann::json agents = nlohmann::json::array();
            for (int a = 0; a < sample.num_learning; ++a) agents.push_back({{"agent", a}, {"verdict", "good"}});
            const nlohmann::json body = {{"episode", k / 10}, {"criterion", criterion}, {"agents", agents}};
            return client.Post("/api/labels", body.dump(), "application/json");
          }
          return client.Get(k % 10 == 5 ? "/api/episodes" : path.c_str());
        };
        const httplib::Result r = send();
        latency[k] = Milliseconds(Clock::now() - start);
        status[k] = r ? r->status : -static_cast<int>(r.error());
      });
    }
    ready.arrive_and_wait();
    const auto burst_start = Clock::now();
    for (auto& t : clients) t.join();
    const double burst_ms = Milliseconds(Clock::now() - burst_start);
    server.Stop();
    serving.join();
    std::filesystem::remove(options.out);

    int failed = 0;
    for (int s : status) failed += s != 200;
    std::sort(latency.begin(), latency.end());
    std::printf("episode %lld (%d steps, %d agents): GET %s, %zu bytes: median %.2f ms, max %.2f ms over %d\n",
                static_cast<long long>(sample.id), sample.length, sample.num_agents, path.c_str(), bytes,
                fetch_ms[fetch_ms.size() / 2], fetch_ms.back(), repeats);
    std::printf("%d concurrent requests (%d submits): %d failed; all answered in %.0f ms; latency median %.1f ms, "
                "max %.1f ms\n",
                requests, submits, failed, burst_ms, latency[latency.size() / 2], latency.back());
    for (int k = 0; k < requests && failed; ++k) {
      if (status[k] != 200) std::printf("  request %d: status %d\n", k, status[k]);
    }
    return failed == 0 ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_label_server: %s\n", e.what());
    return 1;
  }
}
