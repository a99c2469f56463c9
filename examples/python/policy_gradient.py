"""A numpy-only policy-gradient loop (REINFORCE with a normalised advantage) on the batched
environment: one linear softmax policy shared by every pursuer, trained on 64 games at once.
Within a minute on one core the mean episode return rises well above the random policy's.

    PYTHONPATH=build/python python3 examples/python/policy_gradient.py --updates 60

With --reward-model (a model fitted by `prefmarl fit-reward` or prefmarl.fit_reward) it trains on
r + lambda * (R - mean) / std as `prefmarl finetune` does: R, the model's reward of an agent's
trajectory, read online beside the batch and added on the step the trajectory ends.
"""

import argparse
import time

import numpy as np

import prefmarl


def softmax(logits):
    z = np.exp(logits - logits.max(axis=-1, keepdims=True))
    return z / z.sum(axis=-1, keepdims=True)


# Observation layout (docs/usv_pursuit.md): self (x, y, cos, sin, speed, life), the island
# (dx, dy, distance), four other pursuers' and then five evaders' slots of [visible, dx, dy, cos, sin],
# nearest first.
COS, SIN = 2, 3
NEAREST_EVADER = 6 + 3 + 4 * 5


def bearing_features(observations):
    """Sine and cosine of the bearing from each pursuer's heading to its nearest visible evader (0 when
    none is visible): a product of observation entries, which a linear policy cannot form itself."""
    visible = observations[..., NEAREST_EVADER]
    dx, dy = observations[..., NEAREST_EVADER + 1], observations[..., NEAREST_EVADER + 2]
    distance = np.sqrt(dx * dx + dy * dy) + 1e-9
    cos, sin = observations[..., COS], observations[..., SIN]
    return np.stack([visible * (cos * dy - sin * dx) / distance, visible * (cos * dx + sin * dy) / distance], axis=-1)


def train(updates=60, num_envs=64, horizon=128, learning_rate=0.3, gamma=0.99, seed=1, log=print,
          reward_model=None, reward_lambda=1.0):
    env = prefmarl.make_env("usv_pursuit", num_envs=num_envs, seed=seed)
    rng = np.random.default_rng(seed)
    n, p, obs_size, num_actions = env.num_envs, env.num_learning, env.obs_size, env.num_actions
    width = obs_size + 3  # the observation, the two bearing features, a bias
    weights = np.zeros((width, num_actions))
    # Adam's moments: plain gradient steps are too uneven across the observation's features.
    first, second = np.zeros_like(weights), np.zeros_like(weights)
    features = np.ones((horizon, n, p, width))
    actions = np.zeros((horizon, n, p), np.int32)
    rewards = np.zeros((horizon, n, p))
    done = np.zeros((horizon, n, p), bool)
    acted = np.zeros((horizon, n, p), bool)
    observations = env.reset()
    if reward_model is not None:
        reward_model.begin(env)
        reward_mean, reward_std = reward_model.scale
    history = []
    for update in range(1, updates + 1):
        returns_seen, successes = [], []
        for t in range(horizon):
            features[t, ..., :obs_size] = observations
            features[t, ..., obs_size:obs_size + 2] = bearing_features(observations)
            probabilities = softmax(features[t] @ weights)
            # One categorical draw per agent: the first action whose cumulative probability passes u.
            u = rng.random((n, p, 1))
            actions[t] = np.minimum((probabilities.cumsum(axis=-1) < u).sum(axis=-1), num_actions - 1)
            acted[t] = env.alive
            observations, step_rewards, _, _, _ = env.step(actions[t])
            rewards[t] = step_rewards
            done[t] = env.agent_done
            if reward_model is not None:
                reward_model.observe(env)
                learned = (reward_model.terminal_rewards() - reward_mean) / reward_std
                rewards[t] += reward_lambda * np.where(done[t], learned, 0.0)
            for g in np.flatnonzero(env.episode_done):
                summary = env.last_episode(g)
                returns_seen.append(summary["mean_return"])
                successes.append(summary["success"])
        # Discounted returns within the window, cut at each agent's final transition.
        returns = np.zeros_like(rewards)
        running = np.zeros((n, p))
        for t in reversed(range(horizon)):
            running = rewards[t] + gamma * running * ~done[t]
            returns[t] = running
        advantage = returns[acted]
        advantage = (advantage - advantage.mean()) / (advantage.std() + 1e-8)
        x = features[acted]
        probabilities = softmax(x @ weights)
        chosen = np.eye(num_actions)[actions[acted]]
        gradient = x.T @ ((chosen - probabilities) * advantage[:, None]) / len(advantage)
        first = 0.9 * first + 0.1 * gradient
        second = 0.999 * second + 0.001 * gradient**2
        weights += learning_rate * (first / (1 - 0.9**update)) / (np.sqrt(second / (1 - 0.999**update)) + 1e-8)
        if returns_seen:
            history.append((float(np.mean(returns_seen)), float(np.mean(successes))))
            log(f"update {update}: {len(returns_seen)} episodes, mean return {history[-1][0]:.2f}, "
                f"success {100 * history[-1][1]:.0f} %")
    return weights, np.array(history)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--updates", type=int, default=60)
    parser.add_argument("--num-envs", type=int, default=64)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--reward-model", help="a reward model file: train on r + lambda * R")
    parser.add_argument("--lambda", dest="reward_lambda", type=float, default=1.0)
    args = parser.parse_args()
    start = time.perf_counter()
    model = prefmarl.load_reward_model(args.reward_model) if args.reward_model else None
    _, history = train(updates=args.updates, num_envs=args.num_envs, seed=args.seed, reward_model=model,
                       reward_lambda=args.reward_lambda)
    # The first update's episodes are those of the initial policy, uniform over the actions.
    k = max(1, len(history) // 5)
    first, last = history[0], history[-k:].mean(axis=0)
    print(f"uniform policy (update 1): mean return {first[0]:.2f}, success {100 * first[1]:.0f} %; "
          f"last {k} updates: mean return {last[0]:.2f}, success {100 * last[1]:.0f} % "
          f"({time.perf_counter() - start:.0f} s)")


if __name__ == "__main__":
    main()
