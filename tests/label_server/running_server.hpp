// What the label-server tests share: a server on a free loopback port, serving on its own thread
// for the test's lifetime, and the options it is started with.
#pragma once

#include <filesystem>
#include <memory>
#include <string>
#include <thread>

#include <httplib.h>

#include "label_server.hpp"
#include "prefmarl/core/plugin_loader.hpp"

namespace prefmarl::cli {

// The criterion of every test server: in_circle with its defaults.
inline std::shared_ptr<const Evaluator> InCircle() { return LoadedRegistry().Create<Evaluator>("in_circle"); }

class RunningServer {
 public:
  explicit RunningServer(LabelServerOptions options, std::shared_ptr<const Evaluator> suggest = nullptr,
                         UncertaintyOrder order = {})
      : server_(std::move(options), InCircle(), std::move(suggest), std::move(order)) {
    server_.Bind();
    thread_ = std::thread([this] { server_.Serve(); });
  }
  ~RunningServer() {
    server_.Stop();
    thread_.join();
  }
  httplib::Client Client() const {
    httplib::Client client("127.0.0.1", server_.Port());
    client.set_read_timeout(30);
    return client;
  }
  int Port() const { return server_.Port(); }
  std::string Summary() const { return server_.Summary(); }

 private:
  LabelServer server_;
  std::thread thread_;
};

// Options of a server of `episodes` on a free port, writing a new label file `out` as "tester".
inline LabelServerOptions ServerOptions(const std::string& episodes, const std::string& out) {
  LabelServerOptions o;
  o.episodes = episodes;
  o.out = out;
  std::filesystem::remove(o.out);
  o.annotator = "tester";
  o.port = 0;
  return o;
}

}  // namespace prefmarl::cli
