// Reward models and their training: gradients of every network through the NN core's checker,
// the Bradley-Terry trainer (team-level pairs on the agent-level budget, a linear model learning a
// planted preference), and the reward hook adding exactly lambda x standardised R where each
// trajectory ends.
#include <cmath>
#include <functional>
#include <map>
#include <set>

#include <gtest/gtest.h>

#include "prefmarl/core/bradley_terry.hpp"
#include "prefmarl/core/checkpoint.hpp"
#include "prefmarl/core/error.hpp"
#include "prefmarl/core/evaluator.hpp"
#include "prefmarl/core/plugin_loader.hpp"
#include "prefmarl/core/policy.hpp"
#include "prefmarl/nn/gradcheck.hpp"
#include "prefmarl/reward/reward_training.hpp"
#include "reward_problems.hpp"
#include "usv_domain/schema.hpp"

namespace prefmarl {
namespace {

void ExpectGradientsOk(const std::string& model_name, const std::string& params, double step = 1e-2) {
  SCOPED_TRACE(model_name);
  auto model = LoadedRegistry().Create<RewardModel>(model_name, YAML::Load(params));
  model->Configure(UsvInputs(12), 3);
  const std::vector<EpisodeRecord> records = RandomEpisodes(2, 9, 12);
  std::vector<EncodedEpisode> encoded;
  for (const auto& r : records) encoded.push_back(model->Encode(r));
  std::vector<const EncodedEpisode*> batch = {&encoded[0], &encoded[1]};
  model->FitInputStatistics(batch);
  auto params_list = model->Network().Parameters();
  nn::GradCheckOptions options;
  options.step = step;
  const nn::GradCheckResult result = nn::CheckGradients(
      params_list, [&](nn::Tape& tape, std::span<const nn::Var>) { return model->Score(tape, batch); }, options);
  EXPECT_TRUE(result.ok) << result.worst << " (" << result.checked << " elements)";
  EXPECT_GT(result.checked, 100);
}

TEST(RewardModels, GradientsOfEveryNetworkMatchFiniteDifferences) {
  ExpectGradientsOk("gnn_gru", "{node_hidden: 3, message_layers: 2, gru_hidden: 3, head_hidden: 3, max_readout: false}");
  // The max readout is smooth only away from ties between steps: a smaller step stays off them.
  ExpectGradientsOk("gnn_gru", "{node_hidden: 3, message_layers: 2, gru_hidden: 3, head_hidden: 3}", 1e-3);
  ExpectGradientsOk("lstm", "{hidden: 3, head_hidden: 3}");
}

// gnn_gru files written before the trail features existed hold no trail_steps: they were made
// without them, so they are rebuilt with trail_steps 0 and load; new models read trails.
TEST(RewardModels, GnnGruFilesFromBeforeTrailFeaturesRebuildWithout) {
  const ComponentIdentity older{RewardModel::kInterfaceName, "gnn_gru", YAML::Load("{node_hidden: 64, polar_features: true}")};
  const YAML::Node params = StoredParams(older, LoadedRegistry());
  EXPECT_EQ(LoadedRegistry().Create<RewardModel>("gnn_gru", params)->ResolvedParams().GetInt("trail_steps"), 0);
  EXPECT_EQ(LoadedRegistry().Create<RewardModel>("gnn_gru")->ResolvedParams().GetInt("trail_steps"), 10);
}

// gnn_gru's online_precision is recorded in the model file and read back; files from before it
// read float32 (their online rewards stay what they were); another value is refused by name.
TEST(RewardModels, GnnGruOnlinePrecisionIsSavedReadBackAndChecked) {
  auto model = LoadedRegistry().Create<RewardModel>(
      "gnn_gru", YAML::Load("{node_hidden: 4, gru_hidden: 4, head_hidden: 4, online_precision: bf16}"));
  model->Configure(UsvInputs(), 3);
  const std::string path = ::testing::TempDir() + "gnn_gru_online_precision.h5";
  model->Save(path, {});
  EXPECT_EQ(RewardModel::Load(path, LoadedRegistry())->ResolvedParams().GetString("online_precision"), "bf16");
  std::remove(path.c_str());
  const ComponentIdentity older{RewardModel::kInterfaceName, "gnn_gru", YAML::Load("{node_hidden: 64}")};
  EXPECT_EQ(LoadedRegistry()
                .Create<RewardModel>("gnn_gru", StoredParams(older, LoadedRegistry()))
                ->ResolvedParams()
                .GetString("online_precision"),
            "float32");
  try {
    LoadedRegistry().Create<RewardModel>("gnn_gru", YAML::Load("{online_precision: fp16}"));
    FAIL() << "fp16 was accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("online_precision"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("fp16"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("one of float32, bf16"), std::string::npos) << e.what();
  }
}

// gnn_gru's training symmetries: the evaders' indices shuffled (one shuffle for the whole episode)
// and the world turned by one of the square's symmetries about the origin. Every distance (between
// agents, to the island) and every heading relative to the agents stays as recorded, so the
// criteria's verdicts, and with them the pairs, hold for the transformed episode too.
TEST(RewardModels, GnnGruAugmentsTrainingEpisodesWithSymmetriesOfTheGame) {
  auto model = LoadedRegistry().Create<RewardModel>("gnn_gru");
  model->Configure(UsvInputs(80), 1);
  auto plain = LoadedRegistry().Create<RewardModel>("action_mix");
  plain->Configure(UsvInputs(80), 1);
  const auto in_circle = LoadedRegistry().Create<Evaluator>("in_circle", YAML::Load("{circle_radius: 300}"));
  const auto crossing = LoadedRegistry().Create<Evaluator>("crossing");
  const int P = 5, A = 10;
  Rng rng(5);
  std::set<std::vector<float>> orientations;  // where pursuer 1 starts (at 72 degrees): one per symmetry
  int shuffled = 0;
  for (const EpisodeRecord& record : RandomEpisodes(3, 11, 80)) {
    const EncodedEpisode in = model->Encode(record);
    EncodedEpisode ignored;
    EXPECT_FALSE(plain->Augment(plain->Encode(record), ignored, rng)) << "action_mix declares no symmetry";
    for (int draw = 0; draw < 12; ++draw) {
      EncodedEpisode out;
      ASSERT_TRUE(model->Augment(in, out, rng));
      ASSERT_EQ(out.id, in.id);
      ASSERT_EQ(out.action, in.action) << "the learning agents keep their indices and actions";
      ASSERT_EQ(out.last_step, in.last_step);
      ASSERT_EQ(out.features.size(), in.features.size());
      auto row = [&](const EncodedEpisode& e, int t, int a) { return &e.features[(static_cast<std::size_t>(t) * A + a) * usv::kNumStateFields]; };
      // In double, where squares of floats are exact: no fused multiply-add can make the sums of
      // swapped or negated coordinates differ.
      auto norm2 = [](double x, double y) { return x * x + y * y; };
      auto radius2 = [&](const float* s) { return norm2(s[usv::kStateX], s[usv::kStateY]); };
      // Which recorded agent each transformed one is: pursuers themselves, evaders by their track.
      std::vector<int> source(A, -1);
      for (int a = 0; a < A; ++a) {
        for (int b = a < P ? a : P; b < (a < P ? a + 1 : A); ++b) {
          bool same = true;
          for (int t = 0; t <= in.length && same; ++t) {
            const float *o = row(out, t, a), *i = row(in, t, b);
            same = radius2(o) == radius2(i) && o[usv::kStateSpeed] == i[usv::kStateSpeed] && o[usv::kStateLife] == i[usv::kStateLife] &&
                   o[usv::kStateAlive] == i[usv::kStateAlive];
          }
          if (same) source[a] = b;
        }
        ASSERT_GE(source[a], 0) << "transformed agent " << a << " matches no recorded one";
      }
      ASSERT_EQ(std::set<int>(source.begin(), source.end()).size(), static_cast<std::size_t>(A)) << "a permutation";
      shuffled += !std::is_sorted(source.begin(), source.end());
      orientations.insert({row(out, 0, 1)[usv::kStateX], row(out, 0, 1)[usv::kStateY]});
      // Distances between agents are kept exactly (quarter turns and reflections only swap and
      // negate coordinates); headings keep their angle to the agent's bearing from the origin, the
      // same way round for every agent (a reflection reverses them all).
      double turn_sign = 0.0;
      for (int t = 0; t <= in.length; ++t) {
        for (int a = 0; a < A; ++a) {
          const float *o = row(out, t, a), *i = row(in, t, source[a]);
          for (int b = a + 1; b < A; ++b) {
            const float *ob = row(out, t, b), *ib = row(in, t, source[b]);
            ASSERT_EQ(norm2(ob[usv::kStateX] - o[usv::kStateX], ob[usv::kStateY] - o[usv::kStateY]),
                      norm2(ib[usv::kStateX] - i[usv::kStateX], ib[usv::kStateY] - i[usv::kStateY]));
          }
          const double along_o = o[usv::kStateX] * std::cos(o[usv::kStateTheta]) + o[usv::kStateY] * std::sin(o[usv::kStateTheta]);
          const double along_i = i[usv::kStateX] * std::cos(i[usv::kStateTheta]) + i[usv::kStateY] * std::sin(i[usv::kStateTheta]);
          const double across_o = o[usv::kStateX] * std::sin(o[usv::kStateTheta]) - o[usv::kStateY] * std::cos(o[usv::kStateTheta]);
          const double across_i = i[usv::kStateX] * std::sin(i[usv::kStateTheta]) - i[usv::kStateY] * std::cos(i[usv::kStateTheta]);
          ASSERT_NEAR(along_o, along_i, 1e-3);
          if (std::abs(across_i) > 1.0) {
            const double sign = across_o * across_i > 0 ? 1.0 : -1.0;
            if (turn_sign == 0.0) turn_sign = sign;
            ASSERT_EQ(sign, turn_sign);
            ASSERT_NEAR(std::abs(across_o), std::abs(across_i), 1e-3);
          }
        }
      }
      // What InCircle and Crossing read of the pursuers gives the same verdicts after the turn.
      EpisodeRecord turned = record;
      for (int t = 0; t <= record.length; ++t) {
        for (int a = 0; a < P; ++a) {
          const std::size_t k = record.StateIndex(t, a);
          turned.x[k] = row(out, t, a)[usv::kStateX];
          turned.y[k] = row(out, t, a)[usv::kStateY];
          turned.field_values[usv::kTheta][k] = row(out, t, a)[usv::kStateTheta];
        }
      }
      for (const Evaluator* evaluator : {in_circle.get(), crossing.get()}) {
        const LabelRecord before = evaluator->Evaluate(record), after = evaluator->Evaluate(turned);
        for (int a = 0; a < P; ++a) ASSERT_EQ(after.agents[a].verdict, before.agents[a].verdict) << evaluator->ComponentName();
      }
    }
  }
  EXPECT_GE(orientations.size(), 6u) << "the draws cover the square's symmetries";
  EXPECT_GE(shuffled, 30) << "the draws shuffle the evaders";
}

TEST(RewardTraining, ALinearModelLearnsAPlantedPreferenceAndTeamPairsUseTheSameBudget) {
  const std::vector<EpisodeRecord> records = RandomEpisodes(200, 4);
  auto model = LoadedRegistry().Create<RewardModel>("action_mix");
  model->Configure(UsvInputs(), 1);
  const RewardData data = InMemoryData(*model, records, LeftTurnLabels(records));
  RewardTrainingOptions options = SmallProblemOptions(40);
  const RewardTrainingSummary agent = TrainRewardModel(*model, data, options);
  // Left minus right turns separates the labels; a linear model of the shares finds it.
  EXPECT_GT(agent.heldout.accuracy, 0.95) << agent.BriefReport();
  EXPECT_LT(agent.heldout.nll, 0.4) << agent.BriefReport();
  EXPECT_EQ(agent.heldout_episodes, 40u);
  EXPECT_GT(agent.validation_pairs, 0u);

  auto team_model = LoadedRegistry().Create<RewardModel>("action_mix", YAML::Load("{feedback_level: team}"));
  team_model->Configure(UsvInputs(), 1);
  options.level = team_model->DefaultLevel();
  ASSERT_EQ(options.level, FeedbackLevel::kTeam);
  const RewardTrainingSummary team = TrainRewardModel(*team_model, data, options);
  EXPECT_EQ(team.train_pairs, agent.train_pairs) << "both levels see the same amount of feedback";
  EXPECT_EQ(team.validation_pairs, agent.validation_pairs);
  for (const auto& pair : team.training_pairs) ASSERT_EQ(pair.level, FeedbackLevel::kTeam);
  // Scored, like every model, on the held-out agent-level pairs.
  EXPECT_EQ(team.heldout.pairs, agent.heldout.pairs);
  EXPECT_GT(team.heldout.accuracy, 0.5);
}

// Three epochs of action_mix on 120 random episodes with planted labels, options adjusted.
RewardTrainingSummary TrainSmallProblem(const std::function<void(RewardTrainingOptions&)>& adjust) {
  const std::vector<EpisodeRecord> records = RandomEpisodes(120, 6);
  auto model = LoadedRegistry().Create<RewardModel>("action_mix");
  model->Configure(UsvInputs(), 1);
  const RewardData data = InMemoryData(*model, records, LeftTurnLabels(records));
  RewardTrainingOptions options = SmallProblemOptions(3);
  adjust(options);
  return TrainRewardModel(*model, data, options);
}

// The moving average of the weights is what validation scores and the model keeps; the training
// steps themselves go on from the trained weights, so their losses are those of a run without it.
TEST(RewardTraining, WeightAveragingScoresTheAverageAndLeavesTrainingAsItWas) {
  const auto train = [](double weight_average) {
    return TrainSmallProblem([&](RewardTrainingOptions& o) { o.weight_average = weight_average; });
  };
  const RewardTrainingSummary plain = train(0.0), averaged = train(0.9);
  ASSERT_EQ(plain.history.size(), 3u);
  ASSERT_EQ(averaged.history.size(), 3u);
  for (std::size_t e = 0; e < 3; ++e) {
    EXPECT_EQ(averaged.history[e]["train_nll"].get<double>(), plain.history[e]["train_nll"].get<double>()) << "epoch " << e + 1;
    EXPECT_NE(averaged.history[e]["validation_nll"].get<double>(), plain.history[e]["validation_nll"].get<double>())
        << "epoch " << e + 1;
  }
  EXPECT_NE(averaged.rewards, plain.rewards);
  EXPECT_GT(averaged.heldout.accuracy, 0.8) << averaged.BriefReport();
  RewardTrainingOptions options;
  options.weight_average = 1.0;
  std::string error;
  EXPECT_FALSE(options.IsValid(&error));
  EXPECT_NE(error.find("weight_average 1"), std::string::npos) << error;
}

// The per-epoch held-out curve is a diagnostic: off by default, and with it on the run trains,
// validates and keeps exactly what it does without it.
TEST(RewardTraining, HeldOutCurveIsOnlyADiagnostic) {
  const auto train = [](bool heldout_curve) {
    return TrainSmallProblem([&](RewardTrainingOptions& o) { o.heldout_curve = heldout_curve; });
  };
  EXPECT_FALSE(RewardTrainingOptions{}.heldout_curve);
  const RewardTrainingSummary plain = train(false), curved = train(true);
  ASSERT_EQ(plain.history.size(), 3u);
  ASSERT_EQ(curved.history.size(), 3u);
  for (std::size_t e = 0; e < 3; ++e) {
    EXPECT_FALSE(plain.history[e].contains("heldout_accuracy")) << "epoch " << e + 1;
    ASSERT_TRUE(curved.history[e].contains("heldout_accuracy")) << "epoch " << e + 1;
    EXPECT_EQ(curved.history[e]["train_nll"].get<double>(), plain.history[e]["train_nll"].get<double>());
    EXPECT_EQ(curved.history[e]["validation_nll"].get<double>(), plain.history[e]["validation_nll"].get<double>());
  }
  EXPECT_EQ(curved.rewards, plain.rewards);
  // The kept epoch's point on the curve is the final model's score.
  EXPECT_DOUBLE_EQ(curved.history.at(curved.best_epoch - 1)["heldout_accuracy"].get<double>(), curved.heldout.accuracy);
}

// gnn_gru's feed-forward layers learn at feedforward_lr_scale times the learning rate on agent-level
// pairs (at team_feedforward_lr_scale times it on team-level ones) and its GRU at the rate itself,
// once the scales have warmed up (scale_warmup_epochs): they start at 1. Adam's
// first step moves each weight by about its group's rate (the gradient over its own magnitude), so
// one step shows which rate each parameter got, and so which feedback level the trainer asked for.
TEST(RewardTraining, EachParameterLearnsAtTheRateItsModelGivesIt) {
  // Enough episodes that the validation part also gives team-level pairs.
  const std::vector<EpisodeRecord> records = RandomEpisodes(200, 7, 12);
  struct Case {
    FeedbackLevel level;
    double warmup, feedforward_moves;  // the feed-forward layers' first step, in learning rates
  };
  for (const Case& c : {Case{FeedbackLevel::kAgent, 0.0, 3.0}, Case{FeedbackLevel::kAgent, 2.0, 1.0},
                        Case{FeedbackLevel::kTeam, 0.0, 2.0}}) {
    auto model = LoadedRegistry().Create<RewardModel>(
        "gnn_gru", YAML::Load("{node_hidden: 4, gru_hidden: 4, head_hidden: 4, feedforward_lr_scale: 3, "
                              "team_feedforward_lr_scale: 2}"));
    model->Configure(UsvInputs(12), 2);
    const RewardData data = InMemoryData(*model, records, LeftTurnLabels(records));
    const auto named = model->Network().NamedParameters();
    std::vector<nn::Matrix> before;
    for (const auto& [name, p] : named) before.push_back(p->value);
    RewardTrainingOptions options = SmallProblemOptions(1);
    // The whole training part in one step (a team-level step takes batch_episodes / 2 pairs).
    options.batch_episodes = 400;
    options.weight_average = 0.0;  // the model keeps the weights that step left
    options.learning_rate = 1e-3;
    options.scale_warmup_epochs = c.warmup;
    options.level = c.level;
    TrainRewardModel(*model, data, options);
    const std::string label = std::string(c.level == FeedbackLevel::kTeam ? "team" : "agent") + " level, warm-up " +
                              std::to_string(c.warmup);
    for (std::size_t k = 0; k < named.size(); ++k) {
      const bool recurrent = named[k].first.rfind("gru.", 0) == 0;
      EXPECT_EQ(model->LearningRateScale(*named[k].second, FeedbackLevel::kAgent), recurrent ? 1.0 : 3.0) << named[k].first;
      EXPECT_EQ(model->LearningRateScale(*named[k].second, FeedbackLevel::kTeam), recurrent ? 1.0 : 2.0) << named[k].first;
      // The head's output bias shifts every reward alike, which no preference sees: no gradient.
      if (named[k].first == "head.layers.1.bias") continue;
      const double moved = (named[k].second->value - before[k]).cwiseAbs().maxCoeff();
      EXPECT_NEAR(moved, (recurrent ? 1.0 : c.feedforward_moves) * options.learning_rate, 1e-5)
          << named[k].first << ", " << label;
    }
  }
  RewardTrainingOptions options;
  options.scale_warmup_epochs = -1.0;
  std::string error;
  EXPECT_FALSE(options.IsValid(&error));
  EXPECT_NE(error.find("scale_warmup_epochs -1"), std::string::npos) << error;
}

// min_steps raises the epochs of a fit whose training set makes few steps a pass, and patience
// with them; a training set that already makes enough keeps max_epochs and patience.
TEST(RewardTraining, MinStepsGivesASmallTrainingSetMoreEpochsAndPatience) {
  RewardTrainingOptions options;
  options.max_epochs = 12;
  options.patience = 4;
  EXPECT_EQ(PlanEpochs(options, 10).epochs, 12) << "no floor by default";
  options.min_steps = 1000;
  EXPECT_EQ(PlanEpochs(options, 100).epochs, 12) << "1,200 steps already";
  EXPECT_EQ(PlanEpochs(options, 100).patience, 4);
  const EpochPlan small = PlanEpochs(options, 30);  // 360 steps in 12 epochs: 34 reach 1,000
  EXPECT_EQ(small.epochs, 34);
  EXPECT_EQ(small.patience, 12);  // ceil(4 x 34 / 12)
  options.min_steps = -1;
  std::string error;
  EXPECT_FALSE(options.IsValid(&error));
  EXPECT_NE(error.find("min_steps -1"), std::string::npos) << error;

  // A fit of 80 training episodes (72 after validation, 9 steps of 8) runs the raised epochs.
  const std::vector<EpisodeRecord> records = RandomEpisodes(100, 6);
  auto model = LoadedRegistry().Create<RewardModel>("action_mix");
  model->Configure(UsvInputs(), 1);
  const RewardData data = InMemoryData(*model, records, LeftTurnLabels(records));
  RewardTrainingOptions fit = SmallProblemOptions(2);
  fit.min_steps = 45;
  const RewardTrainingSummary summary = TrainRewardModel(*model, data, fit);
  EXPECT_EQ(summary.epochs, 5) << summary.BriefReport();
}

// Label smoothing stops the Bradley-Terry loss pulling the training pairs apart near the margin
// log((1 - eps) / eps) = 1.39 at eps 0.2, where the plain loss keeps widening them; it does not
// reverse them, and a value from 0.5 on is refused by name.
TEST(RewardTraining, LabelSmoothingBoundsTheTrainingMargins) {
  const std::vector<EpisodeRecord> records = RandomEpisodes(100, 7);
  const auto mean_margin = [&](double eps) {
    auto model = LoadedRegistry().Create<RewardModel>("action_mix");
    model->Configure(UsvInputs(), 1);
    const RewardData data = InMemoryData(*model, records, LeftTurnLabels(records));
    RewardTrainingOptions options = SmallProblemOptions(30);
    options.label_smoothing = eps;
    const RewardTrainingSummary summary = TrainRewardModel(*model, data, options);
    double sum = 0.0;
    for (const PreferencePair& p : summary.training_pairs) {
      const std::vector<float>& r = summary.rewards[data.index.at(p.better_episode)];
      sum += r[static_cast<std::size_t>(p.better_agent)] - r[static_cast<std::size_t>(p.worse_agent)];
    }
    return std::pair<double, double>(sum / static_cast<double>(summary.training_pairs.size()), summary.heldout.accuracy);
  };
  const auto [plain, plain_accuracy] = mean_margin(0.0);
  const auto [smoothed, smoothed_accuracy] = mean_margin(0.2);
  EXPECT_GT(plain, 2.5);
  EXPECT_GT(smoothed, 0.5);
  EXPECT_LT(smoothed, 1.6);
  EXPECT_GT(smoothed_accuracy, 0.9);
  EXPECT_GT(plain_accuracy, 0.9);
  RewardTrainingOptions options;
  options.label_smoothing = 0.5;
  std::string error;
  EXPECT_FALSE(options.IsValid(&error));
  EXPECT_NE(error.find("label_smoothing 0.5"), std::string::npos) << error;
}

// cross_episode_weight adds the pairs across a batch's episodes to the loss: the same training
// pairs give other rewards than without it. Team-level training, which has no verdict per agent,
// refuses the option by name.
TEST(RewardTraining, CrossEpisodePairsEnterTheLossAtTheAgentLevelOnly) {
  const std::vector<EpisodeRecord> records = RandomEpisodes(60, 8, 80);
  const auto fit = [&](double weight) {
    auto model = LoadedRegistry().Create<RewardModel>("action_mix");
    model->Configure(UsvInputs(80), 1);
    const RewardData data = InMemoryData(*model, records, LeftTurnLabels(records));
    RewardTrainingOptions options = SmallProblemOptions(3);
    options.cross_episode_weight = weight;
    return TrainRewardModel(*model, data, options);
  };
  const RewardTrainingSummary within = fit(0.0), cross = fit(1.0);
  EXPECT_NE(within.rewards, cross.rewards);
  EXPECT_EQ(within.train_pairs, cross.train_pairs);
  RewardTrainingOptions options;
  options.level = FeedbackLevel::kTeam;
  options.cross_episode_weight = 1.0;
  std::string error;
  EXPECT_FALSE(options.IsValid(&error));
  EXPECT_NE(error.find("cross_episode_weight 1 needs agent-level training"), std::string::npos) << error;
}

TEST(RewardTraining, NoiseFlipsTrainingLabelsOnlyAndBadOptionsAreRefused) {
  const std::vector<EpisodeRecord> records = RandomEpisodes(100, 5);
  auto model = LoadedRegistry().Create<RewardModel>("action_mix");
  model->Configure(UsvInputs(), 1);
  const RewardData data = InMemoryData(*model, records, LeftTurnLabels(records));
  RewardTrainingOptions options;
  options.max_epochs = 1;
  options.noise = 0.10;
  const RewardTrainingSummary s = TrainRewardModel(*model, data, options);
  EXPECT_EQ(s.flipped, 40u);  // round(0.10 x 80 training episodes x 5 pursuers)
  std::string error;
  options.validation_fraction = 0.9;
  EXPECT_FALSE(options.IsValid(&error));
  EXPECT_NE(error.find("validation_fraction 0.9"), std::string::npos) << error;
  EXPECT_THROW(TrainRewardModel(*model, data, options), ConfigError);
  // A criterion every pursuer satisfies gives no pairs: refused, naming it.
  std::vector<LabelRecord> all_good = LeftTurnLabels(records);
  for (auto& r : all_good) {
    for (auto& a : r.agents) a.verdict = Verdict::kGood;
  }
  const RewardData no_pairs = InMemoryData(*model, records, all_good);
  try {
    TrainRewardModel(*model, no_pairs, RewardTrainingOptions{});
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("criterion 'left_turns' gives 0 training"), std::string::npos) << e.what();
  }
}

// Three kinds of pursuer (always action 0, 1 or 2), good with probability 0.8, 0.5 and 0.2: a
// linear model of the action shares can give each kind any score, so the best it can do on the
// training pairs is the Bradley-Terry optimum over the three kinds, which Ceres computes.
TEST(RewardTraining, TheTrainerReachesTheCeresOptimumOnATinyProblem) {
  auto model = LoadedRegistry().Create<RewardModel>("action_mix");
  model->Configure(UsvInputs(), 1);
  Rng rng(17);
  std::vector<EpisodeRecord> records;
  std::vector<LabelRecord> labels;
  const double good_rate[3] = {0.8, 0.5, 0.2};
  for (int e = 0; e < 300; ++e) {
    EpisodeRecord r;
    r.id = 1000 + 3 * e;
    r.num_learning = 5;
    r.num_agents = 10;
    r.length = 4;
    r.action.resize(4 * 5);
    LabelRecord label;
    label.episode = r.id;
    label.criterion = "kinds";
    label.agents.resize(5);
    for (int i = 0; i < 5; ++i) {
      const int kind = (i + e) % 3;
      for (int t = 0; t < 4; ++t) r.action[t * 5 + i] = static_cast<int8_t>(kind);
      label.agents[i].verdict = rng.Uniform() < good_rate[kind] ? Verdict::kGood : Verdict::kPoor;
    }
    records.push_back(r);
    labels.push_back(label);
  }
  const RewardData data = InMemoryData(*model, records, labels);
  RewardTrainingOptions options;
  options.max_epochs = 60;
  options.patience = 60;
  options.learning_rate = 0.05;
  options.threads = 1;
  const RewardTrainingSummary summary = TrainRewardModel(*model, data, options);
  const PairScores reached = ScorePairs(data, PredictRewards(*model, data), summary.training_pairs);

  // Two pursuers of one kind always score alike: such a pair costs log 2 whatever the scores.
  std::vector<BtComparison> comparisons;
  std::size_t same_kind = 0;
  for (const auto& p : summary.training_pairs) {
    const int e = static_cast<int>(p.better_episode - 1000) / 3;
    const int better = (p.better_agent + e) % 3, worse = (p.worse_agent + e) % 3;
    if (better == worse) {
      ++same_kind;
    } else {
      comparisons.push_back({better, worse, 1.0});
    }
  }
  BtFitOptions bt;
  bt.compute_standard_errors = false;
  const BtFitSummary optimum = FitBradleyTerry(3, comparisons, bt);
  const double best = (-optimum.log_likelihood + static_cast<double>(same_kind) * std::log(2.0)) /
                      static_cast<double>(summary.training_pairs.size());
  EXPECT_NEAR(reached.nll, best, 0.01 * best) << "trainer " << reached.nll << ", Ceres optimum " << best;
  EXPECT_GE(reached.nll, best - 1e-6) << "no model can beat the optimum";
  // Every pair here is agent-level within one episode: as one free score per pursuer they are
  // separable, so the optimum the report shows is an infimum of 0.
  const PairOptimum free_scores = BradleyTerryOptimum(summary.training_pairs);
  EXPECT_EQ(free_scores.pairs_in_cycles, 0u);
  EXPECT_DOUBLE_EQ(free_scores.mean_nll, 0.0);
  // Team pairs with a cycle a > b > c > a have a positive optimum.
  const std::vector<PreferencePair> cycle = {PreferencePair::Teams(1, 2), PreferencePair::Teams(2, 3),
                                             PreferencePair::Teams(3, 1), PreferencePair::Teams(1, 4)};
  const PairOptimum cyclic = BradleyTerryOptimum(cycle);
  EXPECT_EQ(cyclic.pairs_in_cycles, 3u);
  EXPECT_NEAR(cyclic.mean_nll, 3.0 * std::log(2.0) / 4.0, 1e-6);
}

// The hook tests' model: action_mix with input statistics of random episodes and scale
// (mean 0.5, std 2), beside 5 games of at most 60 steps.
std::shared_ptr<RewardModel> HookTestModel() {
  auto model = LoadedRegistry().Create<RewardModel>("action_mix");
  model->Configure(UsvInputs(), 2);
  const std::vector<EpisodeRecord> records = RandomEpisodes(10, 6);
  std::vector<EncodedEpisode> encoded;
  std::vector<const EncodedEpisode*> pointers;
  for (const auto& r : records) encoded.push_back(model->Encode(r));
  for (const auto& e : encoded) pointers.push_back(&e);
  model->FitInputStatistics(pointers);
  model->SetScale({0.5, 2.0});
  return model;
}

// Plays 200 steps of random actions in `env` (reset with seed 8) with `hook`, calling
// check(step, rewards) with the rewards the hook made of each step's.
template <typename Check>
void PlayWithHook(Environment& env, LearnedRewardHook& hook, Check check) {
  env.Reset(8);
  hook.OnReset(env);
  auto policy = LoadedRegistry().Create<Policy>("random");
  std::vector<int32_t> actions(env.Alive().size());
  for (int t = 0; t < 200; ++t) {
    policy->Act(env, false, actions);
    env.Step(actions);
    std::vector<float> rewards(env.Rewards().begin(), env.Rewards().end());
    hook.AddRewards(env, actions, rewards);
    check(t, rewards);
  }
}

TEST(LearnedRewardHook, AddsLambdaTimesTheStandardisedRewardWhereTrajectoriesEndAndNowhereElse) {
  auto env = LoadedRegistry().Create<Environment>("usv_pursuit", YAML::Load("{num_envs: 5, max_steps: 60}"));
  const auto model = HookTestModel();
  EXPECT_THROW(LearnedRewardHook(*model, -1.0f), ConfigError);
  LearnedRewardHook hook(*model, 3.0f);
  int early = 0, truncated = 0;
  PlayWithHook(*env, hook, [&](int t, const std::vector<float>& rewards) {
    const auto terminal = model->TerminalRewards();
    for (std::size_t k = 0; k < rewards.size(); ++k) {
      const int e = static_cast<int>(k) / 5;
      const float expected =
          env->Rewards()[k] + (env->AgentDone()[k] ? 3.0f * static_cast<float>((terminal[k] - 0.5) / 2.0) : 0.0f);
      ASSERT_NEAR(rewards[k], expected, 1e-5f) << "step " << t << " slot " << k;
      if (!env->AgentDone()[k]) continue;
      early += !env->EpisodeDone()[e];
      truncated += env->EpisodeDone()[e] && env->Truncated()[e];
    }
  });
  EXPECT_GT(early, 0) << "a pursuer that died before its episode ended";
  EXPECT_GT(truncated, 0) << "an episode cut by the step limit";
}

// The potential-based delivery pays each agent lambda (gamma Phi_{t+1} - Phi_t) on its steps and
// lambda (Phi_T - Phi_{T-1}) on its last, Phi the standardised running reward: discounted over the
// trajectory that is lambda gamma^(T-1) Phi_T, the discounted return of the terminal delivery, and
// unlike it the steps before the end are paid too.
TEST(LearnedRewardHook, PotentialDeliveryGivesTheTerminalDiscountedReturnSpreadOverTheTrajectory) {
  auto env = LoadedRegistry().Create<Environment>("usv_pursuit", YAML::Load("{num_envs: 5, max_steps: 60}"));
  const auto model = HookTestModel();
  constexpr float kLambda = 3.0f, kGamma = 0.9f;
  EXPECT_THROW(LearnedRewardHook(*model, 1.0f, RewardDelivery::kPotential, 0.0f), ConfigError);
  LearnedRewardHook hook(*model, kLambda, RewardDelivery::kPotential, kGamma);
  std::vector<double> discounted(25, 0.0), weight(25, 1.0);
  std::vector<uint8_t> acting(25, 1);  // every pursuer is alive at the start
  int ended = 0, paid_before_the_end = 0;
  PlayWithHook(*env, hook, [&](int t, const std::vector<float>& rewards) {
    const auto terminal = model->TerminalRewards();
    for (std::size_t k = 0; k < rewards.size(); ++k) {
      if (!acting[k]) {
        ASSERT_EQ(rewards[k], env->Rewards()[k]) << "an agent that did not act was paid, step " << t << " slot " << k;
        continue;
      }
      const double learned = rewards[k] - env->Rewards()[k];
      discounted[k] += weight[k] * learned;
      if (!env->AgentDone()[k]) {
        paid_before_the_end += learned != 0.0;
        weight[k] *= kGamma;
        continue;
      }
      const double expected = kLambda * weight[k] * (terminal[k] - 0.5) / 2.0;
      ASSERT_NEAR(discounted[k], expected, 1e-4 * (1.0 + std::abs(expected))) << "step " << t << " slot " << k;
      ++ended;
      discounted[k] = 0.0;
      weight[k] = 1.0;
    }
    acting.assign(env->Alive().begin(), env->Alive().end());
  });
  EXPECT_GT(ended, 20);
  EXPECT_GT(paid_before_the_end, 100) << "the learned reward is paid along the trajectory, not only at its end";
}

}  // namespace
}  // namespace prefmarl
