#include "heuristic.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "prefmarl/core/error.hpp"
#include "usv_pursuit.hpp"

namespace prefmarl::usv {

double InterceptTime(const GameConfig& config, double px, double py, double ex, double ey, double* aim_x,
                     double* aim_y) {
  const double radius = std::sqrt(ex * ex + ey * ey);
  const double arrival = std::max(0.0, (radius - config.island_radius) / config.evader_speed);
  const double ux = radius > 0 ? -ex / radius : 0.0, uy = radius > 0 ? -ey / radius : 0.0;
  // |w + u ve t| = vp t with w = evader - pursuer: a t^2 + 2 h t + c = 0.
  const double wx = ex - px, wy = ey - py;
  const double ve = config.evader_speed, vp = config.pursuer_speed;
  const double a = ve * ve - vp * vp, h = ve * (wx * ux + wy * uy), c = wx * wx + wy * wy;
  double t = std::numeric_limits<double>::infinity();
  if (std::abs(a) < 1e-12) {
    if (h < 0) t = -c / (2 * h);
  } else {
    const double disc = h * h - a * c;
    if (disc >= 0) {
      const double root = std::sqrt(disc);
      const double t1 = (-h - root) / a, t2 = (-h + root) / a;
      const double lo = std::min(t1, t2), hi = std::max(t1, t2);
      t = lo >= 0 ? lo : (hi >= 0 ? hi : t);
    }
  }
  const bool reachable = t <= arrival;
  // Too late: aim where the evader will reach the island's edge.
  if (!reachable) t = arrival;
  *aim_x = ex + ux * ve * t;
  *aim_y = ey + uy * ve * t;
  return reachable ? t : arrival + std::hypot(*aim_x - px, *aim_y - py) / vp;
}

ParamSpecs HeuristicPolicy::Specs() {
  return {ParamSpec::Double("safety_margin", 30.0,
                            "m; clearance from the island and the square's edge that every action keeps")
              .NonNegative()};
}

HeuristicPolicy::HeuristicPolicy(const Params& params) : safety_margin_(params.GetDouble("safety_margin")) {}

void HeuristicPolicy::AssignAtStart(const GameView& game, int* target) {
  const int P = game.config->num_pursuers, E = game.config->num_evaders;
  cost_.resize(static_cast<std::size_t>(P) * E);
  for (int i = 0; i < P; ++i) {
    for (int j = 0; j < E; ++j) {
      cost_[i * E + j] = std::hypot(game.x[P + j] - game.x[i], game.y[P + j] - game.y[i]);
    }
  }
  const Matching& m = solver_.Solve(P, E, cost_);
  for (int i = 0; i < P; ++i) target[i] = m.row_to_col[i] >= 0 ? P + m.row_to_col[i] : -1;
}

void HeuristicPolicy::Reassign(const GameView& game, int* target) {
  const GameConfig& config = *game.config;
  const int P = config.num_pursuers, A = config.NumAgents();
  rows_.clear();
  cols_.clear();
  for (int i = 0; i < P; ++i) {
    if (game.alive[i] && (target[i] < 0 || !game.alive[target[i]])) rows_.push_back(i);
  }
  if (rows_.empty()) return;
  for (int j = P; j < A; ++j) {
    if (!game.alive[j]) continue;
    bool covered = false;
    for (int i = 0; i < P; ++i) covered |= game.alive[i] && target[i] == j;
    if (!covered) cols_.push_back(j);
  }
  auto time_to = [&](int i, int j) {
    double ax, ay;
    return InterceptTime(config, game.x[i], game.y[i], game.x[j], game.y[j], &ax, &ay);
  };
  const int n = static_cast<int>(rows_.size()), m = static_cast<int>(cols_.size());
  if (m > 0) {
    cost_.resize(static_cast<std::size_t>(n) * m);
    for (int r = 0; r < n; ++r) {
      for (int k = 0; k < m; ++k) cost_[r * m + k] = time_to(rows_[r], cols_[k]);
    }
    const Matching& matching = solver_.Solve(n, m, cost_);
    for (int r = 0; r < n; ++r) target[rows_[r]] = matching.row_to_col[r] >= 0 ? cols_[matching.row_to_col[r]] : -1;
  }
  // Pursuers still free (more free pursuers than unchased evaders) join the quickest intercept.
  for (int i : rows_) {
    if (target[i] >= 0 && game.alive[target[i]]) continue;
    target[i] = -1;
    double best = std::numeric_limits<double>::infinity();
    for (int j = P; j < A; ++j) {
      if (!game.alive[j]) continue;
      const double t = time_to(i, j);
      if (t < best) {
        best = t;
        target[i] = j;
      }
    }
  }
}

double HeuristicPolicy::Clearance(const GameView& game, double x, double y, double theta, double speed) const {
  const GameConfig& config = *game.config;
  const double turn = config.max_turn_rate * config.dt;
  const int steps = static_cast<int>(std::ceil(2.0 * kPi / turn)) + 1;
  const double step_length = speed * config.dt;
  const double ct = std::cos(turn), st = std::sin(turn);
  double best = -std::numeric_limits<double>::infinity();
  for (int direction : {-1, 1}) {
    double px = x, py = y, c = std::cos(theta), s = std::sin(theta);
    double least = std::numeric_limits<double>::infinity();
    for (int k = 0; k < steps && least > best; ++k) {
      px += step_length * c;
      py += step_length * s;
      const double island = std::sqrt(px * px + py * py) - config.island_radius;
      const double edge = config.area_half_width - std::max(std::abs(px), std::abs(py));
      least = std::min(least, std::min(island, edge));
      // Rotate the heading by +-turn (exact enough for a look-ahead, and no trigonometry).
      const double nc = c * ct - direction * s * st;
      s = s * ct + direction * c * st;
      c = nc;
    }
    best = std::max(best, least);
  }
  return best;
}

int32_t HeuristicPolicy::Steer(const GameView& game, int i, int target) const {
  const GameConfig& config = *game.config;
  const int num_actions = static_cast<int>(config.heading_actions.size());
  const double speed = config.pursuer_speed;
  // The action changes the heading only after this step's move.
  const double nx = game.x[i] + speed * game.cos_theta[i] * config.dt;
  const double ny = game.y[i] + speed * game.sin_theta[i] * config.dt;
  double desired = game.theta[i];
  if (target >= 0) {
    double ax, ay;
    InterceptTime(config, nx, ny, game.x[target], game.y[target], &ax, &ay);
    desired = std::atan2(ay - ny, ax - nx);
  } else {
    desired = std::atan2(-ny, -nx);  // nothing to chase: return toward the island
  }
  // Far from every hazard, no action can lead into one within a turning circle.
  const double turn_diameter = 2.0 * speed / config.max_turn_rate;
  const double far = safety_margin_ + turn_diameter + 2.0 * speed * config.dt;
  const double island = std::sqrt(nx * nx + ny * ny) - config.island_radius;
  const double edge = config.area_half_width - std::max(std::abs(nx), std::abs(ny));
  const bool check = island < far || edge < far;
  int32_t best_safe = -1, best_any = 0;
  double best_safe_error = std::numeric_limits<double>::infinity();
  double best_clearance = -std::numeric_limits<double>::infinity();
  for (int a = 0; a < num_actions; ++a) {
    const double heading = game.theta[i] + config.Turn(config.heading_actions[a]);
    const double error = std::abs(WrapAngle(desired - heading));
    const double clearance = check ? Clearance(game, nx, ny, heading, speed) : far;
    if (clearance >= safety_margin_ && error < best_safe_error) {
      best_safe_error = error;
      best_safe = a;
    }
    if (clearance > best_clearance) {
      best_clearance = clearance;
      best_any = a;
    }
  }
  return best_safe >= 0 ? best_safe : best_any;
}

void HeuristicPolicy::DoAct(Environment& env, bool /*greedy*/, std::span<int32_t> actions) {
  const auto* game = dynamic_cast<const UsvPursuit*>(&env);
  if (!game) {
    throw ConfigError("policy 'heuristic' drives the environment 'usv_pursuit' only, not '" + env.ComponentName() +
                      "'");
  }
  const int N = env.Spec().num_envs, P = env.Spec().num_learning;
  // Assignments belong to one batch: another batch (or one of another size) starts afresh.
  if (game != last_env_ || static_cast<int>(episode_.size()) != N || static_cast<int>(target_.size()) != N * P) {
    last_env_ = game;
    episode_.assign(N, -1);
    target_.assign(static_cast<std::size_t>(N) * P, -1);
  }
  for (int e = 0; e < N; ++e) {
    const GameView view = game->View(e);
    int* target = &target_[static_cast<std::size_t>(e) * P];
    if (view.step == 0 || episode_[e] != env.EpisodeId(e)) {
      episode_[e] = env.EpisodeId(e);
      AssignAtStart(view, target);
    }
    Reassign(view, target);
    for (int i = 0; i < P; ++i) {
      const std::size_t k = static_cast<std::size_t>(e) * P + i;
      actions[k] = view.alive[i] ? Steer(view, i, target[i]) : -1;
    }
  }
}

}  // namespace prefmarl::usv
