// The paper's agent-wise reward model (section IV-B): at every state a graph whose nodes are all
// agents, one round of message passing into each learning agent, then that agent's node embedding
// before and after each of its steps, with its action, through a GRU over the episode, and an MLP
// head on the hidden state at its last step: R(tau^i, tau^-i).
//
// Nodes (per agent): with `polar_features` (the default) the distance from the origin, the larger
// of |x| and |y| (how near the walls of a square about the origin), the heading against the
// outward bearing (cos, sin); otherwise x, y, cos theta, sin theta. Then v, life, alive,
// learning-agent flag and, with `index_features`, a one-hot of the agent's index (so messages can
// say which evader is where). Edges (learning agent i <- every other agent j): the relative
// position along and across i's bearing from the origin (polar) or in the world frame, and in i's
// heading frame, the distance, the relative heading (cos, sin), whether both are alive; the
// mariner's closest point of approach under constant velocities (time TCPA and distance DCPA), the
// signed distances along both courses to where the two course lines cross; and the rank of j among
// i's alive neighbours of j's team by distance, and of i among j's of i's team (who is whose
// nearest), scaled to [0, 1]. With `trail_steps` W > 0, two more: how near i comes to where j was
// over the last W states, and j to where i was (the least distance from one's position now to the
// other's recorded positions while alive, capped at kMaxTrailDistance): a message sees one state,
// and the sum of messages keeps no memory per neighbour, so without them a GRU cannot tell that a
// boat crossed another's wake. Features are standardised with statistics fitted on the training
// split (saved with the model). With polar features no feature changes when the world turns about
// the origin, which in usv_pursuit (island and square area centred there) changes no outcome.
//
// Training (RewardModel::Augment) scores each episode with the evaders' indices shuffled (they are
// interchangeable; one shuffle per episode, so identities still hold across its steps) and the
// world reflected or turned by a symmetry of the square: more episodes for the same labels.
//
// Messages m_ij = tanh(W_r n_i + W_s n_j + W_e e_ij + b), then `message_layers` - 1 more tanh
// layers per edge, summed over j, then u_i = tanh(W_u [n_i, sum_j m_ij] + b_u). The first layer is
// split by input so that the node terms are computed once per node, not once per edge: the online
// cost per step stays small.
//
// With `max_readout` the head reads, beside the GRU's last hidden state, each embedding unit's
// largest value over the pursuer's states: a threshold on something the whole episode must stay
// under (InCircle's 700 m) is then exact to the metre, where a GRU's memory of a running maximum
// blurs it (the InCircle model of commit 8410a6c got wrong only pairs whose two pursuers came
// within 10 m of each other's farthest point; docs/results/reward_models/README.md, "The max
// readout").
//
// With `online_precision: bf16` the online pass (fine-tuning's reward hook) multiplies in bfloat16
// on a CPU with AVX-512 BF16 (nn/bf16.hpp): the weights of the message layers after the first,
// the node update and the GRU are rounded once at Begin; the first message layer's terms (few
// inputs) and the head (run once per trajectory) stay float32. Offline scoring and
// training always run in float32, so the option changes no fitted model; its online rewards are
// within docs/reward_models.md's measured tolerance of the float32 ones.
//
// The GRU's update gates start chrono-initialised (`gru_memory_steps`): with the usual biases a unit
// halves what it holds every step, so what a pursuer saw at step 0 (Assignment's matching) has to
// be learnt to be kept over a hundred steps, which some seeds took most of the training to find.
#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <numeric>

#include "prefmarl/core/error.hpp"
#include "prefmarl/core/logging.hpp"
#include "prefmarl/core/plugin.hpp"
#include "prefmarl/nn/bf16.hpp"
#include "prefmarl/nn/episode_batch.hpp"
#include "prefmarl/nn/ops.hpp"
#include "prefmarl/nn/recurrent.hpp"
#include "prefmarl/reward/reward_model.hpp"
#include "usv_domain/schema.hpp"

namespace prefmarl {
namespace {

// The model reads the USV game's states (x, y, heading, speed, life, alive) by their columns.
using usv::kNumStateFields;
using usv::kStateAlive;
using usv::kStateLife;
using usv::kStateSpeed;
using usv::kStateTheta;
using usv::kStateX;
using usv::kStateY;

constexpr int kBaseEdgeFeatures = 14, kTrailFeatures = 2;
// Past states the trail features read, at most; and the distance they are capped at (a wake
// farther away than that is no nearer to a crossing than one never seen).
constexpr int kMaxTrailSteps = 32;
constexpr float kMaxTrailDistance = 200.0f;
// Clips of the kinematic features: parallel courses have no crossing and no finite CPA.
constexpr float kMaxTcpa = 120.0f, kMaxCourseDistance = 3000.0f;
constexpr int kBaseNodeFeatures = 8;
// Agents per game the edge features handle (their distance matrix lives on the stack).
constexpr int kMaxAgents = 32;
constexpr float kPi = 3.14159265358979f, kHalfPi = 0.5f * kPi;

// An agent's distance from the origin and the unit vector of its bearing from it (the x axis for
// an agent at the origin).
struct Bearing {
  float r, ux, uy;
};
Bearing BearingOf(const float* state_row) {
  constexpr float kMinRadius = 1e-3f;  // m
  const float x = state_row[kStateX], y = state_row[kStateY], r = std::sqrt(x * x + y * y);
  return r > kMinRadius ? Bearing{r, x / r, y / r} : Bearing{r, 1.0f, 0.0f};
}

class GnnGruNetwork final : public nn::Module {
 public:
  GnnGruNetwork(int node_features, int edge_features, int hidden, int message_layers, int gru_input, int gru_hidden,
                int head_input, int head_hidden)
      : nn::Module("gnn_gru"),
        receiver(node_features, hidden),
        sender(node_features, hidden),
        edge(edge_features, hidden),
        update(node_features + hidden, hidden),
        gru(gru_input, gru_hidden),
        head({head_input, head_hidden, 1}, nn::Activation::kTanh) {
    AddChild("receiver", receiver);
    AddChild("sender", sender);
    AddChild("edge", edge);
    for (int k = 1; k < message_layers; ++k) {
      message.push_back(std::make_unique<nn::Linear>(hidden, hidden));
      AddChild("message." + std::to_string(k), *message.back());
    }
    AddChild("update", update);
    AddChild("gru", gru);
    AddChild("head", head);
  }
  std::string ShapeText() const override {
    return receiver.ShapeText() + "/" + edge.ShapeText() + "/" + gru.ShapeText() + "/" + head.ShapeText();
  }
  void Init(Rng& rng, int gru_memory_steps) {
    for (nn::Linear* l : {&receiver, &sender, &edge, &update}) l->Init(rng, std::sqrt(2.0f));
    for (auto& l : message) l->Init(rng, std::sqrt(2.0f));
    gru.Init(rng);
    if (gru_memory_steps > 0) gru.InitMemory(rng, gru_memory_steps);
    head.Init(rng, std::sqrt(2.0f), 1.0f);
  }
  nn::Linear receiver, sender, edge, update;
  std::vector<std::unique_ptr<nn::Linear>> message;  // layers 2.. of the edge function
  nn::Gru gru;
  nn::Mlp head;
};

class GnnGruStatistics final : public nn::Module {
 public:
  GnnGruStatistics(int node_features, int edge_features)
      : nn::Module("gnn_gru_statistics"), nodes(node_features), edges(edge_features) {
    AddChild("nodes", nodes);
    AddChild("edges", edges);
  }
  std::string ShapeText() const override { return nodes.ShapeText() + "/" + edges.ShapeText(); }
  nn::Standardizer nodes, edges;
};

// The states before one state that its trail features read, most recent first.
struct PastStates {
  const float* state[kMaxTrailSteps];
  int count = 0;
};

// The online pass's weights in bfloat16 (online_precision: bf16), packed at Begin: the layers
// with a deep enough input to gain. The first message layer's node and edge terms (inputs of
// 14-16 features) ran slower in bf16 than in float32, so they stay float32.
struct Bf16Layers {
  nn::Bf16Weight update, gru_ih, gru_hh;
  std::vector<nn::Bf16Weight> message;
};

// Buffers of one graph pass over S states (grow-only, so a warmed-up pass allocates nothing).
struct GraphBuffers {
  std::vector<float> nodes, receivers, edges;
  std::vector<int32_t> edge_receiver, edge_sender, receiver_node;
};

class GnnGru final : public RewardModel {
 public:
  explicit GnnGru(const Params& p)
      : hidden_(static_cast<int>(p.GetInt("node_hidden"))),
        message_layers_(static_cast<int>(p.GetInt("message_layers"))),
        gru_hidden_(static_cast<int>(p.GetInt("gru_hidden"))),
        head_hidden_(static_cast<int>(p.GetInt("head_hidden"))),
        index_features_(p.GetBool("index_features")),
        permute_others_(p.GetBool("augment_permute_others")),
        square_symmetry_(p.GetBool("augment_square_symmetry")),
        polar_features_(p.GetBool("polar_features")),
        trail_steps_(static_cast<int>(p.GetInt("trail_steps"))),
        gru_memory_steps_(static_cast<int>(p.GetInt("gru_memory_steps"))),
        max_readout_(p.GetBool("max_readout")),
        feedforward_lr_scale_(p.GetDouble("feedforward_lr_scale")),
        team_feedforward_lr_scale_(p.GetDouble("team_feedforward_lr_scale")),
        online_bf16_(p.GetString("online_precision") == "bf16"),
        edge_features_(kBaseEdgeFeatures + (trail_steps_ > 0 ? kTrailFeatures : 0)) {}

  static ParamSpecs Declare(const std::string& level) {
    return {FeedbackLevelSpec(level),
            ParamSpec::Int("node_hidden", 64, "width of the messages and node embeddings").Min(1),
            ParamSpec::Int("message_layers", 2, "tanh layers of the per-edge message function").Min(1).Max(4),
            ParamSpec::Int("gru_hidden", 64, "GRU hidden state per agent").Min(1),
            ParamSpec::Int("head_hidden", 64, "hidden width of the reward head").Min(1),
            ParamSpec::Bool("index_features", true, "one-hot agent index in the node features"),
            ParamSpec::Bool("augment_permute_others", true,
                            "training: shuffle the indices of the agents that do not learn (interchangeable in "
                            "usv_pursuit: the evaders), the same shuffle over a whole episode"),
            ParamSpec::Bool("augment_square_symmetry", true,
                            "training: turn the world by a random one of the 8 symmetries of a square centred "
                            "on the origin (usv_pursuit's area and island; off for a game without them)"),
            ParamSpec::Bool("polar_features", true,
                            "positions and headings against the bearing from the origin, so that turning the world "
                            "about it changes no feature (usv_pursuit's island is there); false: world axes"),
            ParamSpec::Int("trail_steps", 10,
                           "past states whose positions the trail features of each edge read (how near each "
                           "boat comes to the other's recent track; 0 = no trail features)")
                .Min(0)
                .Max(kMaxTrailSteps)
                .InOlderFiles(YAML::Node(0)),
            ParamSpec::Int("gru_memory_steps", 300,
                           "initialisation: the GRU's update gates start keeping their state for 1 to this many "
                           "steps, spread log-uniformly (chrono initialisation; usv_pursuit's episodes last at most 300; 0 = the usual "
                           "uniform biases)")
                .Min(0)
                .Max(100000)
                .InOlderFiles(YAML::Node(0)),
            ParamSpec::Bool("max_readout", true,
                            "the head also reads the largest value each embedding unit took over the agent's states "
                            "(what was most extreme over an episode, kept exactly rather than in the GRU's memory)")
                .InOlderFiles(YAML::Node(false)),
            ParamSpec::Double("feedforward_lr_scale", 2.0,
                              "training on agent-level pairs: the message-passing layers and the head learn at this "
                              "multiple of the learning rate, the GRU at the rate itself (its memory over a whole "
                              "episode is upset by steps that suit the layers of one state)")
                .Positive()
                .InOlderFiles(YAML::Node(1.0)),
            ParamSpec::Double("team_feedforward_lr_scale", 1.0,
                              "the same on team-level pairs, whose sums over a team's pursuers stalled at larger "
                              "feed-forward steps (docs/reward_models.md)")
                .Positive()
                .InOlderFiles(YAML::Node(1.0)),
            ParamSpec::String("online_precision", "float32",
                              "products of the online pass (fine-tuning's reward hook): float32, or bf16 on a CPU "
                              "with AVX-512 BF16 (about twice the products per second; rewards within "
                              "docs/reward_models.md's tolerance of float32's; float32 where the CPU lacks it)")
                .Choices({"float32", "bf16"})
                .InOlderFiles(YAML::Node("float32"))};
  }

 protected:
  bool ReadsObservations() const override { return false; }
  bool DoGivesRunningRewards() const override { return true; }

  void DoConfigure(const RewardModelInputs& inputs, uint64_t seed) override {
    P_ = inputs.num_learning;
    A_ = inputs.num_agents;
    if (A_ > kMaxAgents) {
      throw ConfigError("reward model '" + ComponentName() + "' handles at most " + std::to_string(kMaxAgents) +
                        " agents per game, the environment has " + std::to_string(A_));
    }
    K_ = inputs.num_actions;
    F_ = kBaseNodeFeatures + (index_features_ ? A_ : 0);
    E_ = P_ * (A_ - 1);
    network_ = std::make_unique<GnnGruNetwork>(F_, edge_features_, hidden_, message_layers_, 2 * hidden_ + K_, gru_hidden_,
                                               gru_hidden_ + (max_readout_ ? 2 * hidden_ : 0), head_hidden_);
    statistics_ = std::make_unique<GnnGruStatistics>(F_, edge_features_);
    Rng rng(seed);
    network_->Init(rng, gru_memory_steps_);
  }

  nn::Module& DoNetwork() override { return *network_; }
  double DoLearningRateScale(const nn::Parameter& parameter, FeedbackLevel level) const override {
    for (const nn::Parameter* recurrent : network_->gru.Parameters()) {
      if (recurrent == &parameter) return 1.0;
    }
    return level == FeedbackLevel::kTeam ? team_feedforward_lr_scale_ : feedforward_lr_scale_;
  }
  nn::Module& DoStatistics() override { return *statistics_; }

  void DoEncode(const EpisodeRecord& e, EncodedEpisode& out) const override {
    usv::RequireGameStateFields(e.state_fields, "reward model '" + ComponentName() + "'");
    const std::size_t states = static_cast<std::size_t>(e.length) + 1;
    out.features.resize(states * A_ * kNumStateFields);
    for (std::size_t t = 0; t < states; ++t) {
      for (int a = 0; a < A_; ++a) {
        const std::size_t k = e.StateIndex(static_cast<int>(t), a);
        float* row = &out.features[k * kNumStateFields];
        row[kStateX] = e.x[k];
        row[kStateY] = e.y[k];
        row[kStateTheta] = e.field_values[usv::kTheta][k];
        row[kStateSpeed] = e.field_values[usv::kSpeed][k];
        row[kStateLife] = e.field_values[usv::kLife][k];
        row[kStateAlive] = e.alive[k] ? 1.0f : 0.0f;
      }
    }
  }

  void DoFitInputStatistics(std::span<const EncodedEpisode* const> training) override {
    statistics_->nodes.Begin();
    statistics_->edges.Begin();
    std::vector<float> nodes(static_cast<std::size_t>(A_) * F_), edges(static_cast<std::size_t>(E_) * edge_features_);
    const std::size_t block = static_cast<std::size_t>(A_) * kNumStateFields;
    // Every state of up to 2,000 episodes spread over the split: plenty for means and spreads.
    const std::size_t stride = std::max<std::size_t>(1, training.size() / 2000);
    for (std::size_t k = 0; k < training.size(); k += stride) {
      const EncodedEpisode& e = *training[k];
      for (int t = 0; t <= e.length; ++t) {
        const float* state = &e.features[static_cast<std::size_t>(t) * block];
        NodeFeatures(state, nodes.data());
        EdgeFeatures(state, PastInEpisode(state, t, block), edges.data());
        for (int a = 0; a < A_; ++a) statistics_->nodes.Add(&nodes[static_cast<std::size_t>(a) * F_]);
        for (int j = 0; j < E_; ++j) statistics_->edges.Add(&edges[static_cast<std::size_t>(j) * edge_features_]);
      }
    }
    statistics_->nodes.Finish();
    statistics_->edges.Finish();
  }

  bool DoAugment(const EncodedEpisode& in, EncodedEpisode& out, Rng& rng) const override {
    if (!permute_others_ && !square_symmetry_) return false;
    int order[kMaxAgents];
    std::iota(order, order + A_, 0);
    if (permute_others_) std::shuffle(order + P_, order + A_, rng);
    // g = 4 * reflect + quarter turns: reflect in the x axis first, then turn.
    const int g = square_symmetry_ ? static_cast<int>(rng() % 8) : 0;
    const int turns = g % 4;
    const bool reflect = g >= 4;
    out.features.resize(in.features.size());
    const std::size_t states = in.features.size() / (static_cast<std::size_t>(A_) * kNumStateFields);
    for (std::size_t t = 0; t < states; ++t) {
      for (int a = 0; a < A_; ++a) {
        const float* from = &in.features[(t * A_ + order[a]) * kNumStateFields];
        float* to = &out.features[(t * A_ + a) * kNumStateFields];
        std::copy_n(from, kNumStateFields, to);
        float x = from[kStateX], y = reflect ? -from[kStateY] : from[kStateY];
        float theta = reflect ? -from[kStateTheta] : from[kStateTheta];
        for (int k = 0; k < turns; ++k) {
          const float turned_x = -y;
          y = x;
          x = turned_x;
        }
        to[kStateX] = x;
        to[kStateY] = y;
        to[kStateTheta] = std::remainder(theta + static_cast<float>(turns) * kHalfPi, 2.0f * kPi);
      }
    }
    return true;
  }

  nn::Var DoScore(nn::Tape& tape, std::span<const EncodedEpisode* const> batch) override {
    layout_.Begin(P_);
    for (const EncodedEpisode* e : batch) layout_.Add(e->length, e->action);
    layout_.Finish();
    const std::size_t block = static_cast<std::size_t>(A_) * kNumStateFields;
    state_rows_.resize(static_cast<std::size_t>(layout_.States()) * block);
    for (int b = 0; b < layout_.Episodes(); ++b) {
      std::copy(batch[b]->features.begin(), batch[b]->features.end(),
                state_rows_.begin() + static_cast<std::ptrdiff_t>(layout_.StateRow(b, 0) * block));
    }
    // Each state's step in its episode, so that trail features read no other episode's states.
    state_step_.resize(static_cast<std::size_t>(layout_.States()));
    for (int b = 0; b < layout_.Episodes(); ++b) {
      std::iota(state_step_.begin() + layout_.StateRow(b, 0), state_step_.begin() + layout_.StateRow(b, batch[b]->length) + 1, 0);
    }
    const nn::Var u = Graph(tape, offline_, state_rows_.data(), layout_.States(), [&](int64_t s) {
      const float* state = state_rows_.data() + static_cast<std::size_t>(s) * block;
      return PastInEpisode(state, state_step_[static_cast<std::size_t>(s)], block);
    });
    // GRU rows (t, b, i): embeddings of the states before and after step t, and the action.
    const int rows = layout_.Rows(), R = layout_.Sequences();
    onehot_.assign(static_cast<std::size_t>(rows) * K_, 0.0f);
    layout_.ForEachValidRow(1.0, [&](int64_t row, int, int, int, int action) { onehot_[row * K_ + action] = 1.0f; });
    h0_.assign(static_cast<std::size_t>(R) * gru_hidden_, 0.0f);
    const nn::Var embeddings = nn::ConcatCols({nn::PackStates(u, layout_, 0), nn::PackStates(u, layout_, 1)});
    const nn::Var x = nn::ConcatCols({embeddings, tape.Constant(onehot_.data(), rows, K_)});
    const nn::Var h = network_->gru.Sequence(tape, x, tape.Constant(h0_.data(), R, gru_hidden_), layout_.Mask(tape),
                                             layout_.Steps());
    const nn::Var last = nn::LastRows(h, layout_);
    return network_->head.Forward(tape, max_readout_ ? nn::ConcatCols({last, nn::MaxOverSteps(embeddings, layout_)}) : last);
  }

  void DoBegin(const Environment& env) override {
    usv::RequireGameStateFields(env.Spec().state_fields, "reward model '" + ComponentName() + "'");
    PackOnlineWeights();
    N_ = env.Spec().num_envs;
    const std::size_t slots = static_cast<std::size_t>(N_) * P_;
    hidden_state_.assign(slots * gru_hidden_, 0.0f);
    embedding_.assign(slots * hidden_, 0.0f);
    if (max_readout_) largest_.assign(slots * 2 * hidden_, kNoneYet);
    alive_.assign(env.Alive().begin(), env.Alive().end());
    // One chunk of whole games per thread, each with its own tape and buffers: one hand-over per
    // step instead of one per operation, which is what a step of small products costs most.
    const int chunks = std::max(1, std::min(nn::NumThreads(), N_));
    chunks_.resize(static_cast<std::size_t>(chunks));
    for (int c = 0; c < chunks; ++c) {
      if (!chunks_[c]) chunks_[c] = std::make_unique<OnlineChunk>();
      OnlineChunk& chunk = *chunks_[c];
      chunk.first = N_ * c / chunks;
      chunk.games = N_ * (c + 1) / chunks - chunk.first;
      const std::size_t chunk_slots = static_cast<std::size_t>(chunk.games) * P_;
      chunk.x.assign(chunk_slots * (2 * hidden_ + K_), 0.0f);
      chunk.mask.assign(chunk_slots, 0.0f);
      chunk.states.assign(static_cast<std::size_t>(chunk.games) * A_ * kNumStateFields, 0.0f);
      chunk.done_rows.reserve(chunk_slots);
      chunk.going_rows.reserve(chunk_slots);
      chunk.reset_games.resize(static_cast<std::size_t>(chunk.games));
      std::iota(chunk.reset_games.begin(), chunk.reset_games.end(), chunk.first);
      chunk.trail.assign(static_cast<std::size_t>(chunk.games) * trail_steps_ * A_ * kNumStateFields, 0.0f);
      chunk.trail_count.assign(static_cast<std::size_t>(chunk.games), 0);
      chunk.trail_head.assign(static_cast<std::size_t>(chunk.games), 0);
    }
    nn::ParallelChunks(chunks, [&](int c) {
      OnlineChunk& chunk = *chunks_[c];
      const std::size_t block = static_cast<std::size_t>(A_) * kNumStateFields;
      std::copy_n(env.StateRows().begin() + static_cast<std::ptrdiff_t>(chunk.first * block), chunk.games * block,
                  chunk.states.begin());
      Embed(chunk, chunk.games);
    });
  }

  void DoObserve(const Environment& env, std::span<const int32_t> actions, std::span<float> terminal,
                 std::span<float> running) override {
    nn::ParallelChunks(static_cast<int>(chunks_.size()),
                       [&](int c) { ObserveChunk(*chunks_[c], env, actions, terminal, running); });
    std::copy(env.Alive().begin(), env.Alive().end(), alive_.begin());
  }

 private:
  // The online state of one chunk of games [first, first + games).
  struct OnlineChunk {
    int first = 0, games = 0;
    GraphBuffers graph;
    nn::Tape tape{nn::Tape::Mode::kInference};
    std::vector<float> x, mask, states;
    std::vector<int32_t> done_rows, going_rows;  // rows whose trajectory ended / goes on this step
    std::vector<int> reset_games;  // Embed's games: every game at Begin, then those that restarted
    // Per game its last trail_steps states, a ring: trail_head is the slot written next.
    std::vector<float> trail;
    std::vector<int> trail_count, trail_head;
  };

  // Online: the recorded past states of the chunk's game j, most recent first.
  PastStates PastInTrail(const OnlineChunk& chunk, int j) const {
    PastStates past;
    past.count = chunk.trail_count[static_cast<std::size_t>(j)];
    const std::size_t block = static_cast<std::size_t>(A_) * kNumStateFields;
    for (int k = 0; k < past.count; ++k) {
      const int slot = (chunk.trail_head[static_cast<std::size_t>(j)] - 1 - k + trail_steps_) % trail_steps_;
      past.state[k] = &chunk.trail[(static_cast<std::size_t>(j) * trail_steps_ + slot) * block];
    }
    return past;
  }
  void PushTrail(OnlineChunk& chunk, int j, const float* state) const {
    if (trail_steps_ == 0) return;
    const std::size_t block = static_cast<std::size_t>(A_) * kNumStateFields;
    int& head = chunk.trail_head[static_cast<std::size_t>(j)];
    std::copy_n(state, block, &chunk.trail[(static_cast<std::size_t>(j) * trail_steps_ + head) * block]);
    head = (head + 1) % trail_steps_;
    int& count = chunk.trail_count[static_cast<std::size_t>(j)];
    count = std::min(count + 1, trail_steps_);
  }

  // Offline: the states before `state`, the state of step `step` of an episode whose states lie
  // one after another.
  PastStates PastInEpisode(const float* state, int step, std::size_t block) const {
    PastStates past;
    past.count = std::min(step, trail_steps_);
    for (int k = 0; k < past.count; ++k) past.state[k] = state - static_cast<std::size_t>(k + 1) * block;
    return past;
  }

  // One step of the chunk's games (DoObserve's work; slots are (game, agent) rows).
  void ObserveChunk(OnlineChunk& chunk, const Environment& env, std::span<const int32_t> actions,
                    std::span<float> terminal, std::span<float> running) {
    const std::size_t block = static_cast<std::size_t>(A_) * kNumStateFields;
    const std::size_t base = static_cast<std::size_t>(chunk.first) * P_, slots = static_cast<std::size_t>(chunk.games) * P_;
    const auto episode_done = env.EpisodeDone();
    // The state after this step: for games that just ended, the one before the auto-reset.
    for (int j = 0; j < chunk.games; ++j) {
      const int e = chunk.first + j;
      const auto& source = episode_done[e] ? env.FinalStateRows() : env.StateRows();
      std::copy_n(source.begin() + static_cast<std::ptrdiff_t>(e * block), block, chunk.states.begin() + j * block);
    }
    const int width = 2 * hidden_ + K_;
    std::fill(chunk.x.begin(), chunk.x.end(), 0.0f);
    nn::Tape& tape = chunk.tape;
    tape.Reset();
    const nn::Var next = Graph(
        tape, chunk.graph, chunk.states.data(), chunk.games,
        [&](int64_t j) { return PastInTrail(chunk, static_cast<int>(j)); }, online_products_);
    const auto next_value = tape.Value(next);
    for (int j = 0; j < chunk.games; ++j) PushTrail(chunk, j, chunk.states.data() + j * block);
    for (std::size_t k = 0; k < slots; ++k) {
      float* row = &chunk.x[k * width];
      std::copy_n(&embedding_[(base + k) * hidden_], hidden_, row);
      std::copy_n(next_value.data() + k * hidden_, hidden_, row + hidden_);
      chunk.mask[k] = alive_[base + k] ? 1.0f : 0.0f;
      if (alive_[base + k]) row[2 * hidden_ + actions[base + k]] = 1.0f;
    }
    float* hidden = &hidden_state_[base * gru_hidden_];
    const int rows = static_cast<int>(slots);
    const nn::Var x = tape.Constant(chunk.x.data(), rows, width), h_before = tape.Constant(hidden, rows, gru_hidden_),
                  mask = tape.Constant(chunk.mask.data(), rows, 1);
    const nn::Var h = online_products_
                          ? network_->gru.StepBf16(tape, x, h_before, mask, online_products_->gru_ih, online_products_->gru_hh)
                          : network_->gru.Step(tape, x, h_before, mask);
    std::copy_n(tape.Value(h).data(), slots * gru_hidden_, hidden);
    std::copy_n(next_value.data(), slots * hidden_, &embedding_[base * hidden_]);
    // The largest embeddings before and after the steps each agent acted on (MaxOverSteps offline).
    float* largest = max_readout_ ? &largest_[base * 2 * hidden_] : nullptr;
    for (std::size_t k = 0; largest != nullptr && k < slots; ++k) {
      if (chunk.mask[k] == 0.0f) continue;
      const float* row = &chunk.x[k * width];
      float* l = largest + k * 2 * hidden_;
      for (int c = 0; c < 2 * hidden_; ++c) l[c] = std::max(l[c], row[c]);
    }
    const auto done = env.AgentDone();
    chunk.done_rows.clear();
    for (std::size_t k = 0; k < slots; ++k) {
      if (done[base + k]) chunk.done_rows.push_back(static_cast<int32_t>(k));
    }
    // R of the rows' trajectories: the head on their recurrent state (and largest embeddings).
    const auto score = [&](const std::vector<int32_t>& score_rows, std::span<float> out) {
      if (score_rows.empty()) return;
      nn::Var last = nn::GatherRows(tape.Constant(hidden, rows, gru_hidden_), score_rows);
      if (max_readout_) last = nn::ConcatCols({last, nn::GatherRows(tape.Constant(largest, rows, 2 * hidden_), score_rows)});
      const auto r = tape.Value(network_->head.Forward(tape, last));
      for (std::size_t j = 0; j < score_rows.size(); ++j) out[base + score_rows[j]] = r(static_cast<int>(j), 0);
    };
    score(chunk.done_rows, terminal);
    if (!running.empty()) {
      chunk.going_rows.clear();
      for (std::size_t k = 0; k < slots; ++k) {
        if (chunk.mask[k] != 0.0f && !done[base + k]) chunk.going_rows.push_back(static_cast<int32_t>(k));
      }
      score(chunk.going_rows, running);
    }
    // Games that started a new episode: fresh recurrent state, embeddings of their state 0.
    int restarted = 0;
    for (int j = 0; j < chunk.games; ++j) {
      const int e = chunk.first + j;
      if (!episode_done[e]) continue;
      std::fill_n(hidden_state_.begin() + static_cast<std::ptrdiff_t>(e) * P_ * gru_hidden_, P_ * gru_hidden_, 0.0f);
      if (max_readout_) {
        std::fill_n(largest_.begin() + static_cast<std::ptrdiff_t>(e) * P_ * 2 * hidden_, P_ * 2 * hidden_, kNoneYet);
      }
      chunk.trail_count[static_cast<std::size_t>(j)] = 0;
      chunk.trail_head[static_cast<std::size_t>(j)] = 0;
      std::copy_n(env.StateRows().begin() + static_cast<std::ptrdiff_t>(e * block), block,
                  chunk.states.begin() + restarted * block);
      chunk.reset_games[static_cast<std::size_t>(restarted++)] = e;
    }
    if (restarted > 0) Embed(chunk, restarted);
  }

  // Node features of one state (A rows of F).
  void NodeFeatures(const float* state, float* out) const {
    for (int a = 0; a < A_; ++a) {
      const float* s = state + static_cast<std::size_t>(a) * kNumStateFields;
      float* f = out + static_cast<std::size_t>(a) * F_;
      if (polar_features_) {
        // The heading against the outward bearing from the origin, and the distance to the origin
        // and (as the larger coordinate) to the walls of a square about it.
        const Bearing b = BearingOf(s);
        const float c = std::cos(s[kStateTheta]), sn = std::sin(s[kStateTheta]);
        f[0] = b.r;
        f[1] = std::max(std::abs(s[kStateX]), std::abs(s[kStateY]));
        f[2] = c * b.ux + sn * b.uy;
        f[3] = sn * b.ux - c * b.uy;
      } else {
        f[0] = s[kStateX];
        f[1] = s[kStateY];
        f[2] = std::cos(s[kStateTheta]);
        f[3] = std::sin(s[kStateTheta]);
      }
      f[4] = s[kStateSpeed];
      f[5] = s[kStateLife];
      f[6] = s[kStateAlive];
      f[7] = a < P_ ? 1.0f : 0.0f;
      if (index_features_) {
        std::fill_n(f + kBaseNodeFeatures, A_, 0.0f);
        f[kBaseNodeFeatures + a] = 1.0f;
      }
    }
  }

  // Edge features of one state (E rows: receiver i = 0..P-1, then sender j != i ascending), with
  // `past` the states before it that the trail features read.
  void EdgeFeatures(const float* state, const PastStates& past, float* out) const {
    auto row = [&](int a) { return state + static_cast<std::size_t>(a) * kNumStateFields; };
    float distance[kMaxAgents * kMaxAgents], cos_theta[kMaxAgents], sin_theta[kMaxAgents];
    // Positions are within a few km, so the plain square root needs no hypot's overflow guard.
    for (int a = 0; a < A_; ++a) {
      cos_theta[a] = std::cos(row(a)[kStateTheta]);
      sin_theta[a] = std::sin(row(a)[kStateTheta]);
      distance[a * kMaxAgents + a] = 0.0f;
      for (int b = a + 1; b < A_; ++b) {
        const float dx = row(b)[kStateX] - row(a)[kStateX], dy = row(b)[kStateY] - row(a)[kStateY];
        distance[a * kMaxAgents + b] = distance[b * kMaxAgents + a] = std::sqrt(dx * dx + dy * dy);
      }
    }
    // Rank of `target` among the alive agents of target's team, by distance from `from`.
    auto rank = [&](int from, int target) {
      const bool learning = target < P_;
      const float d = distance[from * kMaxAgents + target];
      int closer = 0, team = 0;
      for (int k = learning ? 0 : P_; k < (learning ? P_ : A_); ++k) {
        if (k == from || row(k)[kStateAlive] == 0.0f) continue;
        ++team;
        closer += k != target && distance[from * kMaxAgents + k] < d;
      }
      return team > 1 ? static_cast<float>(closer) / static_cast<float>(team - 1) : 0.0f;
    };
    float trail[kMaxAgents * kMaxAgents];
    if (trail_steps_ > 0) TrailDistances(state, past, trail);
    int k = 0;
    for (int i = 0; i < P_; ++i) {
      const float* si = row(i);
      const float ci = cos_theta[i], sn = sin_theta[i];
      const Bearing bi = BearingOf(si);
      for (int j = 0; j < A_; ++j) {
        if (j == i) continue;
        const float* sj = row(j);
        const float cj = cos_theta[j], snj = sin_theta[j];
        const float dx = sj[kStateX] - si[kStateX], dy = sj[kStateY] - si[kStateY];
        const float dtheta = sj[kStateTheta] - si[kStateTheta];
        // Closest point of approach with both holding course and speed.
        const float vx = sj[kStateSpeed] * cj - si[kStateSpeed] * ci, vy = sj[kStateSpeed] * snj - si[kStateSpeed] * sn;
        const float vv = vx * vx + vy * vy;
        const float tcpa = vv > 1e-6f ? std::clamp(-(dx * vx + dy * vy) / vv, -kMaxTcpa, kMaxTcpa) : 0.0f;
        const float cx = dx + vx * tcpa, cy = dy + vy * tcpa;
        const float dcpa = std::sqrt(cx * cx + cy * cy);
        // Where the course lines cross: p_i + a_i d_i = p_j + a_j d_j.
        const float cross = ci * snj - sn * cj;
        float ai = kMaxCourseDistance, aj = kMaxCourseDistance;
        if (std::abs(cross) > 1e-4f) {
          ai = std::clamp((dx * snj - dy * cj) / cross, -kMaxCourseDistance, kMaxCourseDistance);
          aj = std::clamp((dx * sn - dy * ci) / cross, -kMaxCourseDistance, kMaxCourseDistance);
        }
        const bool both = si[kStateAlive] != 0.0f && sj[kStateAlive] != 0.0f;
        float* f = out + static_cast<std::size_t>(k++) * edge_features_;
        if (polar_features_) {
          // The offset along and across the receiver's bearing from the origin.
          f[0] = dx * bi.ux + dy * bi.uy;
          f[1] = -dx * bi.uy + dy * bi.ux;
        } else {
          f[0] = dx;
          f[1] = dy;
        }
        f[2] = distance[i * kMaxAgents + j];
        f[3] = dx * ci + dy * sn;
        f[4] = -dx * sn + dy * ci;
        f[5] = std::cos(dtheta);
        f[6] = std::sin(dtheta);
        f[7] = both ? 1.0f : 0.0f;
        f[8] = tcpa;
        f[9] = dcpa;
        f[10] = ai;
        f[11] = aj;
        f[12] = both ? rank(i, j) : 1.0f;
        f[13] = both ? rank(j, i) : 1.0f;
        if (trail_steps_ > 0) {
          f[14] = si[kStateAlive] != 0.0f ? std::sqrt(trail[i * kMaxAgents + j]) : kMaxTrailDistance;
          f[15] = sj[kStateAlive] != 0.0f ? std::sqrt(trail[j * kMaxAgents + i]) : kMaxTrailDistance;
        }
      }
    }
  }

  // trail[now * kMaxAgents + owner]: the squared distance from agent `now`'s position in `state` to
  // the nearest of `owner`'s positions in `past` where it was alive, capped at kMaxTrailDistance.
  // One pass per past state over every pair, on positions gathered first (a dead owner's placed
  // too far to count), so that the inner loop over owners vectorises.
  void TrailDistances(const float* state, const PastStates& past, float* trail) const {
    constexpr float kFar = 1e9f;  // m: farther than the cap from every position in the area
    std::fill_n(trail, static_cast<std::size_t>(A_) * kMaxAgents, kMaxTrailDistance * kMaxTrailDistance);
    float then_x[kMaxAgents], then_y[kMaxAgents];
    for (int k = 0; k < past.count; ++k) {
      for (int b = 0; b < A_; ++b) {
        const float* then = past.state[k] + static_cast<std::size_t>(b) * kNumStateFields;
        const bool alive = then[kStateAlive] != 0.0f;
        then_x[b] = alive ? then[kStateX] : kFar;
        then_y[b] = alive ? then[kStateY] : kFar;
      }
      for (int a = 0; a < A_; ++a) {
        const float x = state[static_cast<std::size_t>(a) * kNumStateFields + kStateX],
                    y = state[static_cast<std::size_t>(a) * kNumStateFields + kStateY];
        float* nearest = trail + static_cast<std::size_t>(a) * kMaxAgents;
        for (int b = 0; b < A_; ++b) {
          const float dx = then_x[b] - x, dy = then_y[b] - y;
          nearest[b] = std::min(nearest[b], dx * dx + dy * dy);
        }
      }
    }
  }

  // Node embeddings u of the learning agents of S states (S*P x hidden; row s*P + i); past_of(s)
  // gives the PastStates of state s.
  template <typename PastOf>
  nn::Var Graph(nn::Tape& tape, GraphBuffers& g, const float* states, int S, const PastOf& past_of,
                const Bf16Layers* bf16 = nullptr) {
    const std::size_t nodes = static_cast<std::size_t>(S) * A_, receivers = static_cast<std::size_t>(S) * P_,
                      edges = static_cast<std::size_t>(S) * E_;
    g.nodes.resize(nodes * F_);
    g.receivers.resize(receivers * F_);
    g.edges.resize(edges * edge_features_);
    if (g.edge_receiver.size() < edges) {
      g.edge_receiver.resize(edges);
      g.edge_sender.resize(edges);
      for (std::size_t s = 0, k = 0; k < edges; ++s) {
        for (int i = 0; i < P_; ++i) {
          for (int j = 0; j < A_; ++j) {
            if (j == i) continue;
            g.edge_receiver[k] = static_cast<int32_t>(s * P_ + i);
            g.edge_sender[k] = static_cast<int32_t>(s * A_ + j);
            ++k;
          }
        }
      }
    }
    nn::ParallelFor(S, 400.0 * A_, [&](int64_t begin, int64_t end) {
      for (int64_t s = begin; s < end; ++s) {
        const float* state = states + static_cast<std::size_t>(s) * A_ * kNumStateFields;
        float* node_rows = &g.nodes[static_cast<std::size_t>(s) * A_ * F_];
        float* edge_rows = &g.edges[static_cast<std::size_t>(s) * E_ * edge_features_];
        NodeFeatures(state, node_rows);
        EdgeFeatures(state, past_of(s), edge_rows);
        statistics_->nodes.Apply(node_rows, A_);
        statistics_->edges.Apply(edge_rows, E_);
        std::copy_n(node_rows, static_cast<std::size_t>(P_) * F_, &g.receivers[static_cast<std::size_t>(s) * P_ * F_]);
      }
    });
    const nn::Var n = tape.Constant(g.nodes.data(), static_cast<int>(nodes), F_);
    const nn::Var r = tape.Constant(g.receivers.data(), static_cast<int>(receivers), F_);
    const nn::Var e = tape.Constant(g.edges.data(), static_cast<int>(edges), edge_features_);
    const std::span<const int32_t> to(g.edge_receiver.data(), edges), from(g.edge_sender.data(), edges);
    // A tanh layer in float32, or with bf16 its packed copy.
    const auto dense_tanh = [&](nn::Linear& layer, const nn::Bf16Weight* packed, nn::Var x) {
      return packed ? nn::AffineActivationBf16(x, *packed, tape.Param(layer.Bias()), nn::Activation::kTanh)
                    : layer.Forward(tape, x, nn::Activation::kTanh);
    };
    nn::Var messages = nn::TanhOfGatheredSum(network_->receiver.Forward(tape, r), to, network_->sender.Forward(tape, n),
                                             from, network_->edge.Forward(tape, e));
    for (std::size_t k = 0; k < network_->message.size(); ++k) {
      messages = dense_tanh(*network_->message[k], bf16 ? &bf16->message[k] : nullptr, messages);
    }
    const nn::Var summed = nn::ScatterAddRows(messages, to, static_cast<int>(receivers));
    return dense_tanh(network_->update, bf16 ? &bf16->update : nullptr, nn::ConcatCols({r, summed}));
  }

  // With online_precision bf16 on a CPU that has it, the online pass's weights rounded to
  // bfloat16 (once per Begin: the weights may have been trained since the last one).
  void PackOnlineWeights() {
    if (!online_bf16_) return;
    if (!nn::Bf16ProductsSupported()) {
      static bool told = false;
      if (!told) {
        Log().info("{}: online_precision bf16 needs AVX-512 BF16, which this CPU lacks; the online pass runs in float32",
                   ComponentName());
        told = true;
      }
      return;
    }
    GnnGruNetwork& net = *network_;
    bf16_.message.resize(net.message.size());
    for (std::size_t k = 0; k < net.message.size(); ++k) bf16_.message[k].Pack(net.message[k]->Weight().value);
    bf16_.update.Pack(net.update.Weight().value);
    bf16_.gru_ih.Pack(net.gru.WeightIh().value);
    bf16_.gru_hh.Pack(net.gru.WeightHh().value);
    online_products_ = &bf16_;
  }

  // Online: embeddings of the first `count` states of chunk.states into embedding_, for the games
  // chunk.reset_games[0 .. count), whose trails are empty (a state 0); the states join the trails.
  void Embed(OnlineChunk& chunk, int count) {
    nn::Tape& tape = chunk.tape;
    tape.Reset();
    const auto u = tape.Value(
        Graph(tape, chunk.graph, chunk.states.data(), count, [](int64_t) { return PastStates{}; }, online_products_));
    const std::size_t block = static_cast<std::size_t>(A_) * kNumStateFields;
    for (int j = 0; j < count; ++j) {
      PushTrail(chunk, chunk.reset_games[static_cast<std::size_t>(j)] - chunk.first, chunk.states.data() + j * block);
      std::copy_n(u.data() + static_cast<std::size_t>(j) * P_ * hidden_, P_ * hidden_,
                  embedding_.begin() + static_cast<std::ptrdiff_t>(chunk.reset_games[static_cast<std::size_t>(j)]) * P_ * hidden_);
    }
  }

  int hidden_, message_layers_, gru_hidden_, head_hidden_;
  bool index_features_, permute_others_, square_symmetry_, polar_features_;
  int trail_steps_, gru_memory_steps_;
  bool max_readout_;
  double feedforward_lr_scale_, team_feedforward_lr_scale_;
  bool online_bf16_;
  int edge_features_;
  int P_ = 0, A_ = 0, K_ = 0, F_ = 0, E_ = 0, N_ = 0;
  std::unique_ptr<GnnGruNetwork> network_;
  std::unique_ptr<GnnGruStatistics> statistics_;
  // Offline batch buffers.
  GraphBuffers offline_;
  nn::EpisodeBatch layout_;
  std::vector<float> state_rows_, onehot_, h0_;
  std::vector<int> state_step_;
  // Online state: per (game, agent) the GRU state, the embedding of the current state, the
  // largest embeddings before and after its steps so far (max_readout), alive; and the chunks of
  // games the threads step.
  static constexpr float kNoneYet = -std::numeric_limits<float>::infinity();
  std::vector<float> hidden_state_, embedding_, largest_;
  std::vector<uint8_t> alive_;
  std::vector<std::unique_ptr<OnlineChunk>> chunks_;
  // online_precision bf16: the packed weights, and online_products_ pointing at them once packed
  // (null: the online pass in float32).
  Bf16Layers bf16_;
  const Bf16Layers* online_products_ = nullptr;
};

}  // namespace
}  // namespace prefmarl

PREFMARL_PLUGIN("gnn_gru") {
  using namespace prefmarl;
  registrar.Add<RewardModel>("gnn_gru",
                             "GNN-GRU agent-wise reward model (paper IV-B): message passing over all agents per "
                             "state, a GRU over each agent's steps, a head at its last step",
                             GnnGru::Declare("agent"), [](const Params& p) { return std::make_unique<GnnGru>(p); });
  registrar.Add<RewardModel>("team_level",
                             "The paper's team-level baseline: the gnn_gru network trained on team-level pairs "
                             "(team reward = sum of its agents' rewards)",
                             GnnGru::Declare("team"), [](const Params& p) { return std::make_unique<GnnGru>(p); });
}
