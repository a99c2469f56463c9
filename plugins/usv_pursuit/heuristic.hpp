// `heuristic`: the scripted pursuer baseline of the USV game.
//
// At an episode's first step, pursuers are matched one to one to evaders by exact minimum total
// distance (prefmarl/core/matching.hpp). Each pursuer then steers for the lead-intercept point of its
// evader: the first point of the evader's path to the island (evaders head for the island centre)
// that the pursuer can reach no later than the evader. When an assigned evader dies (or its
// pursuer does), the freed pursuers are matched by minimum total intercept time to the evaders
// nobody chases; pursuers left over join the evader they can intercept first. Before an action is
// taken it is checked against the island and the operating square: an action is safe when, after
// it, a full turning circle one way or the other stays `safety_margin` clear of both. The safe
// action closest to the desired heading wins; with none safe, the one with the most clearance.
#pragma once

#include <cstdint>
#include <vector>

#include "game.hpp"
#include "prefmarl/core/matching.hpp"
#include "prefmarl/core/policy.hpp"

namespace prefmarl::usv {

class HeuristicPolicy final : public Policy {
 public:
  explicit HeuristicPolicy(const Params& params);
  static ParamSpecs Specs();

 protected:
  void DoAct(Environment& env, bool greedy, std::span<int32_t> actions) override;

 private:
  void AssignAtStart(const GameView& game, int* target);
  void Reassign(const GameView& game, int* target);
  // Index of the action to take for pursuer i chasing global agent index `target` (-1: none).
  int32_t Steer(const GameView& game, int i, int target) const;
  // Least clearance (m, negative = hit) from the island and the square's edge over a full turning
  // circle from (x, y) with `theta`, for the better of the two turning directions.
  double Clearance(const GameView& game, double x, double y, double theta, double speed) const;

  double safety_margin_;
  const Environment* last_env_ = nullptr;  // the batch the per-game state below belongs to
  std::vector<int64_t> episode_;   // [game] episode the assignment belongs to
  std::vector<int> target_;        // [game][pursuer] global index of the chased evader, or -1
  AssignmentSolver solver_;
  std::vector<double> cost_;
  std::vector<int> rows_, cols_;
};

// Time (s) for a pursuer at (px, py) to meet an evader at (ex, ey) that heads for the island
// centre, and the meeting point. When the pursuer cannot get there before the evader reaches the
// island, the point is the evader's arrival point and the time is its arrival time plus the
// pursuer's travel to that point (so a late pursuer ranks behind every timely one).
double InterceptTime(const GameConfig& config, double px, double py, double ex, double ey, double* aim_x,
                     double* aim_y);

}  // namespace prefmarl::usv
