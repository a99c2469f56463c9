"""Random agents through the PettingZoo-style parallel adapter: a few episodes of usv_pursuit with
actions sampled from each agent's action space, and a picture of the last one's final state.

    PYTHONPATH=build/python python3 examples/python/random_agents.py --episodes 3 --svg final.svg
"""

import argparse

import prefmarl


def play(episodes=3, seed=0, svg=None):
    env = prefmarl.parallel_env("usv_pursuit", render_mode="svg")
    summaries = []
    for k in range(episodes):
        observations, infos = env.reset(seed=seed) if k == 0 else env.reset()
        for agent in env.possible_agents:
            env.action_space(agent).seed(seed + k)
        total = {agent: 0.0 for agent in env.agents}
        while env.agents:
            actions = {agent: env.action_space(agent).sample() for agent in env.agents}
            observations, rewards, terminations, truncations, infos = env.step(actions)
            for agent, reward in rewards.items():
                total[agent] += reward
        outcome = next(iter(infos.values()))
        summaries.append((outcome["episode"], outcome["outcome"], outcome["length"], total))
        print(f"episode {outcome['episode']}: {outcome['outcome']} after {outcome['length']} steps, "
              f"returns {', '.join(f'{a} {r:.0f}' for a, r in total.items())}")
    if svg:
        with open(svg, "w") as f:
            f.write(env.render())
    env.close()
    return summaries


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=3)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--svg", help="write a picture of the game after the last episode here")
    args = parser.parse_args()
    play(args.episodes, args.seed, args.svg)


if __name__ == "__main__":
    main()
