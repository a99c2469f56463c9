"""Fine-tunes the committed base policy in PyTorch on the game's reward plus a learned one.

PyTorch is optional: this example needs Debian's python3-torch (apt-get install python3-torch),
nothing else of prefmarl does; without it the script says so and exits with status 0.

    PYTHONPATH=build/python python3 examples/python/finetune_torch.py [--updates 50] [--seed 1]

1. The base policy's weights (policy.weights(), PyTorch's layouts) go into two torch.nn.Sequential
   MLPs, the actor and the critic; the torch actor's greedy actions are checked against the C++
   policy's on a batch of observations.
2. A reward model for the Crossing criterion is fitted (prefmarl.fit_reward, a small agent-level
   gnn_gru) on episodes of the base policy labelled by the crossing evaluator, or read with
   --reward-model.
3. PPO on the batched environment with r + lambda * (R - mean) / std, as `prefmarl finetune` trains:
   R read online beside the games (begin / observe / terminal_rewards) and added on the step each
   pursuer's trajectory ends; the first --warmup-updates train only the critic.
4. Before and after, the greedy torch policy plays the same evaluation episodes, which the crossing
   evaluator labels: success, Crossing satisfaction, and the learned reward, read online and
   checked against the model's offline scores of the recorded episodes.
"""

import argparse
import os
import sys
import tempfile
import time

import numpy as np

try:
    import torch
except ImportError:
    if __name__ != "__main__":
        raise
    print("finetune_torch.py needs PyTorch (Debian: apt-get install python3-torch); skipped")
    sys.exit(0)

import prefmarl

CRITERION = "crossing"
# The evaluation seed of the base policy's report (models/base/evaluation.json).
EVALUATION_SEED = 20260000
# A small agent-level gnn_gru (docs/reward_models.md, "Sizes"): seconds to fit on 2,000 episodes.
REWARD_MODEL = "gnn_gru"
REWARD_MODEL_PARAMS = {"node_hidden": 16, "message_layers": 1, "gru_hidden": 32, "head_hidden": 32, "threads": 1}


def torch_mlp(weights, prefix):
    """The MLP `prefix` ("actor" or "critic") of a trained policy as torch.nn.Sequential(Linear, Tanh,
    ..., Linear): policy.weights()' `<prefix>.layers.<i>.*` is module 2 * i (docs/python.md)."""
    count = sum(1 for name in weights if name.startswith(prefix + ".layers.") and name.endswith(".weight"))
    modules = []
    for i in range(count):
        out_size, in_size = weights[f"{prefix}.layers.{i}.weight"].shape
        modules.append(torch.nn.Linear(in_size, out_size))
        if i + 1 < count:
            modules.append(torch.nn.Tanh())
    mlp = torch.nn.Sequential(*modules)
    mlp.load_state_dict({f"{2 * i}.{part}": torch.from_numpy(weights[f"{prefix}.layers.{i}.{part}"])
                         for i in range(count) for part in ("weight", "bias")})
    return mlp


def greedy_actions(actor, observations, alive):
    """The most likely action of each alive agent, -1 for the others, as Policy.act(greedy=True) gives."""
    with torch.no_grad():
        best = actor(torch.tensor(observations)).argmax(dim=-1).numpy()
    return np.where(alive, best, -1).astype(np.int32)


def greedy_mismatches(policy, actor, games=64, steps=40, seed=2):
    """Plays `steps` steps of `games` games with the C++ policy and counts the alive agents whose torch
    greedy action differs from the policy's greedy action on the same observations."""
    env = prefmarl.make_env("usv_pursuit", num_envs=games, seed=seed, num_threads=1)
    env.reset()
    compared = mismatches = 0
    for _ in range(steps):
        ours = greedy_actions(actor, env.observations, env.alive)
        theirs = policy.act(env.observations, env.alive, greedy=True)
        compared += int(env.alive.sum())
        mismatches += int((ours != theirs).sum())
        env.step(policy.act(env))
    return compared, mismatches


def fit_crossing_reward(folder, episodes, seed, epochs, log=print):
    """A reward model of Crossing fitted on `episodes` sampled episodes of the base policy, labelled by
    the crossing evaluator: prefmarl rollout, label and fit-reward from Python."""
    start = time.perf_counter()
    base = prefmarl.load_policy(base_policy_path())
    dataset, labels = os.path.join(folder, "episodes.h5"), os.path.join(folder, f"{CRITERION}.jsonl")
    env = prefmarl.make_env("usv_pursuit", num_envs=min(50, episodes), seed=seed, num_threads=1)
    prefmarl.rollout(base, env, episodes=episodes, seed=seed, out=dataset)
    evaluator = prefmarl.make_evaluator(CRITERION)
    prefmarl.write_labels(labels, [evaluator.label(e) for e in prefmarl.read_episodes(dataset)])
    summary = prefmarl.fit_reward(dataset, labels, REWARD_MODEL, os.path.join(folder, "fit"), seed=seed,
                                  params={"max_epochs": epochs, **REWARD_MODEL_PARAMS})
    log(f"reward model: {REWARD_MODEL} on {episodes} episodes of the base policy labelled by {CRITERION}, "
        f"held-out accuracy {100 * summary['heldout_accuracy']:.1f} % ({time.perf_counter() - start:.0f} s)")
    return prefmarl.load_reward_model(summary["model_path"])


def base_policy_path():
    return os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "models", "base", "policy.h5")


def evaluate(actor, model, episodes, seed=EVALUATION_SEED):
    """The greedy torch policy on episodes 0..episodes-1 of `seed` (one per game), recorded and labelled
    by the crossing evaluator. `learned` is the mean standardised learned reward of the pursuers,
    read online; `online_offline_gap` the largest difference between it and the model's offline
    score of the recorded episodes."""
    env = prefmarl.make_env("usv_pursuit", num_envs=episodes, seed=seed, num_threads=1)
    env.record()
    env.reset()
    model.begin(env)
    online = {}
    while len(online) < episodes or any(len(agents) < env.num_learning for agents in online.values()):
        env.step(greedy_actions(actor, env.observations, env.alive))
        model.observe(env)
        terminal = model.terminal_rewards()
        for g, i in zip(*np.nonzero(env.agent_done)):
            episode = env.last_episode(g)["id"] if env.episode_done[g] else env.episode_ids()[g]
            if episode < episodes:
                online.setdefault(int(episode), {})[int(i)] = float(terminal[g, i])
    env.stop_recording()
    recorded = sorted((e for e in env.take_episodes() if e.id < episodes), key=lambda e: e.id)
    online_rewards = np.array([[online[e.id][i] for i in range(env.num_learning)] for e in recorded])
    offline_rewards = np.array(model.score(recorded))
    evaluator = prefmarl.make_evaluator(CRITERION)
    mean, std = model.scale
    return {
        "episodes": len(recorded),
        "success": float(np.mean([e.success for e in recorded])),
        "mean_return": float(np.mean([e.reward.sum(axis=0).mean() for e in recorded])),
        "satisfaction": prefmarl.satisfaction([evaluator.label(e) for e in recorded])["satisfaction"],
        "learned": float(np.mean((online_rewards - mean) / std)),
        "online_offline_gap": float(np.abs(online_rewards - offline_rewards).max()),
    }


def finetune(actor, critic, model, updates, num_envs=64, horizon=128, reward_lambda=2.0, warmup_updates=2,
             seed=1, actor_lr=5e-4, critic_lr=1e-3, clip=0.2, entropy_coef=0.01, gamma=0.99, gae_lambda=0.98,
             epochs=4, minibatch_size=4096, max_grad_norm=0.5, log=print):
    """PPO (the base policy's IPPO settings, docs/ippo.md, on smaller batches) on
    r + reward_lambda * (R - mean) / std, in place on `actor` and `critic`. Returns one row per update:
    episodes ended, their mean return and success, the mean standardised learned reward of the
    trajectories that ended, the policy loss (nan while only the critic trains)."""
    env = prefmarl.make_env("usv_pursuit", num_envs=num_envs, seed=seed, num_threads=1)
    sampling = torch.Generator().manual_seed(seed)
    actor_optimizer = torch.optim.Adam(actor.parameters(), lr=actor_lr, eps=1e-5)
    critic_optimizer = torch.optim.Adam(critic.parameters(), lr=critic_lr, eps=1e-5)
    n, p, obs_size = env.num_envs, env.num_learning, env.obs_size
    observations = torch.zeros((horizon, n, p, obs_size))
    actions = torch.zeros((horizon, n, p), dtype=torch.long)
    log_probs = torch.zeros((horizon, n, p))
    values = torch.zeros((horizon, n, p))
    rewards = torch.zeros((horizon, n, p))
    done = torch.zeros((horizon, n, p), dtype=torch.bool)
    acted = torch.zeros((horizon, n, p), dtype=torch.bool)
    env.reset()
    model.begin(env)
    reward_mean, reward_std = model.scale
    history = []
    for update in range(1, updates + 1):
        returns_seen, successes, learned_seen = [], [], []
        with torch.no_grad():
            for t in range(horizon):
                observations[t] = torch.tensor(env.observations)
                acted[t] = torch.tensor(env.alive)
                logits = actor(observations[t])
                actions[t] = torch.multinomial(torch.softmax(logits, -1).reshape(n * p, -1), 1,
                                               generator=sampling).reshape(n, p)
                log_probs[t] = torch.log_softmax(logits, -1).gather(-1, actions[t].unsqueeze(-1)).squeeze(-1)
                values[t] = critic(observations[t]).squeeze(-1)
                env.step(actions[t].numpy().astype(np.int32))
                model.observe(env)
                ended = env.agent_done
                learned = (model.terminal_rewards() - reward_mean) / reward_std
                rewards[t] = torch.tensor(env.rewards + reward_lambda * np.where(ended, learned, 0.0))
                done[t] = torch.tensor(ended)
                learned_seen.extend(learned[ended])
                # Cut by the time limit, not ended: the final observation's value stands for the rest.
                truncated = torch.tensor(env.truncations)
                if truncated.any():
                    final = torch.tensor(env.final_observations)[truncated]
                    rewards[t][truncated] += gamma * critic(final).squeeze(-1)
                for g in np.flatnonzero(env.episode_done):
                    summary = env.last_episode(g)
                    returns_seen.append(summary["mean_return"])
                    successes.append(summary["success"])
            # GAE per agent over the steps it acted, cut at each final transition.
            advantages = torch.zeros_like(rewards)
            next_value = critic(torch.tensor(env.observations)).squeeze(-1)
            next_advantage = torch.zeros((n, p))
            for t in reversed(range(horizon)):
                carry = (~done[t]).float()
                delta = rewards[t] + gamma * next_value * carry - values[t]
                advantage = delta + gamma * gae_lambda * carry * next_advantage
                advantages[t] = torch.where(acted[t], advantage, advantages[t])
                next_value = torch.where(acted[t], values[t], next_value)
                next_advantage = torch.where(acted[t], advantage, next_advantage)
            targets = advantages + values
        batch = [x[acted] for x in (observations, actions, log_probs, advantages, targets)]
        policy_losses = []
        for _ in range(epochs):
            order = torch.randperm(len(batch[0]), generator=sampling)
            for first in range(0, len(order), minibatch_size):
                obs, act, old_log_prob, adv, target = (x[order[first:first + minibatch_size]] for x in batch)
                value_loss = 0.5 * (critic(obs).squeeze(-1) - target).pow(2).mean()
                critic_optimizer.zero_grad()
                value_loss.backward()
                torch.nn.utils.clip_grad_norm_(critic.parameters(), max_grad_norm)
                critic_optimizer.step()
                if update <= warmup_updates:
                    continue
                adv = (adv - adv.mean()) / (adv.std() + 1e-8)
                distribution = torch.distributions.Categorical(logits=actor(obs))
                ratio = torch.exp(distribution.log_prob(act) - old_log_prob)
                policy_loss = -torch.min(ratio * adv, ratio.clamp(1 - clip, 1 + clip) * adv).mean()
                loss = policy_loss - entropy_coef * distribution.entropy().mean()
                actor_optimizer.zero_grad()
                loss.backward()
                torch.nn.utils.clip_grad_norm_(actor.parameters(), max_grad_norm)
                actor_optimizer.step()
                policy_losses.append(float(policy_loss))
        row = (len(returns_seen), float(np.mean(returns_seen)) if returns_seen else float("nan"),
               float(np.mean(successes)) if successes else float("nan"),
               float(np.mean(learned_seen)) if learned_seen else float("nan"),
               float(np.mean(policy_losses)) if policy_losses else float("nan"))
        history.append(row)
        phase = "critic only" if update <= warmup_updates else "actor and critic"
        log(f"update {update} ({phase}): {row[0]} episodes, mean return {row[1]:.2f}, success {100 * row[2]:.0f} %, "
            f"learned reward {row[3]:+.2f} std")
    return history


def summary_line(name, result):
    return (f"{name}: success {100 * result['success']:.1f} %, {CRITERION} satisfaction "
            f"{100 * result['satisfaction']:.1f} %, mean return {result['mean_return']:.2f}, "
            f"learned reward {result['learned']:+.3f} std")


def run(args, log=print):
    """The whole example; returns the greedy check, the evaluations before and after and the history."""
    start = time.perf_counter()
    torch.manual_seed(args.seed)
    torch.set_num_threads(args.threads)
    model = prefmarl.load_reward_model(args.reward_model) if args.reward_model else None
    policy = prefmarl.load_policy(base_policy_path())
    weights = policy.weights()
    actor, critic = torch_mlp(weights, "actor"), torch_mlp(weights, "critic")
    compared, mismatches = greedy_mismatches(policy, actor)
    log(f"torch actor against the C++ policy: {mismatches} of {compared} greedy actions differ")
    with tempfile.TemporaryDirectory() as scratch:
        folder = args.out or scratch
        os.makedirs(folder, exist_ok=True)
        if model is None:
            model = fit_crossing_reward(folder, args.episodes, args.seed, args.reward_epochs, log)
        before = evaluate(actor, model, args.eval_episodes)
        log(summary_line(f"base policy, greedy, {before['episodes']} episodes", before))
        history = finetune(actor, critic, model, args.updates, num_envs=args.num_envs, horizon=args.horizon,
                           reward_lambda=args.reward_lambda, warmup_updates=args.warmup_updates, seed=args.seed,
                           log=log)
        after = evaluate(actor, model, args.eval_episodes)
        log(summary_line("fine-tuned, greedy, same episodes", after))
        if args.out:
            torch.save({"actor": actor.state_dict(), "critic": critic.state_dict()},
                       os.path.join(args.out, "policy.pt"))
    steps = args.updates * args.num_envs * args.horizon
    log(f"learned reward online against offline scores: largest difference "
        f"{max(before['online_offline_gap'], after['online_offline_gap']):.1e}; "
        f"{steps} env-steps of fine-tuning, {time.perf_counter() - start:.0f} s in all")
    return {"compared": compared, "mismatches": mismatches, "before": before, "after": after, "history": history}


def at_least(low, kind=int):
    """An argparse type: a number of `kind` that is at least `low`."""
    def parse(text):
        value = kind(text)
        if value < low:
            raise argparse.ArgumentTypeError(f"must be >= {low}, got {text}")
        return value
    return parse


def parse_args(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--updates", type=at_least(1), default=50, help="PPO updates (default 50)")
    parser.add_argument("--num-envs", type=at_least(1), default=64, help="games stepped at once (default 64)")
    parser.add_argument("--horizon", type=at_least(1), default=128, help="steps per game per update (default 128)")
    parser.add_argument("--warmup-updates", type=at_least(0), default=2,
                        help="first updates that train only the critic (default 2)")
    parser.add_argument("--lambda", dest="reward_lambda", type=at_least(0.0, float), default=2.0,
                        help="weight of the learned reward (default 2)")
    parser.add_argument("--episodes", type=at_least(1), default=2000,
                        help="labelled episodes the reward model is fitted on (default 2000)")
    parser.add_argument("--reward-epochs", type=at_least(1), default=6,
                        help="epochs of fitting the reward model (default 6)")
    parser.add_argument("--reward-model", help="a reward model file to use instead of fitting one")
    parser.add_argument("--eval-episodes", type=at_least(1), default=500,
                        help="evaluation episodes before and after (default 500)")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--threads", type=at_least(1), default=1, help="torch's threads (default 1)")
    parser.add_argument("--out", help="a folder to keep the dataset, the reward model and policy.pt in")
    return parser.parse_args(argv)


if __name__ == "__main__":
    prefmarl.set_log_level("warn")
    try:
        run(parse_args())
    except prefmarl.Error as error:
        sys.exit(f"finetune_torch.py: {error}")
