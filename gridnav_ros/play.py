# Copyright 2026 gridnav_ros developers
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

"""``gridnav play RUN_DIR|POLICY_FILE`` (or ``gridnav eval``): watch what a run learned.

Plays ``--episodes`` episodes of the trained policy, greedy and with no learning, on the run's world (a
grid, the skid-steer grid, a Gymnasium environment, the arena) and prints each one's figures and their
mean beside the exact optimum where the world has one.  ``--video FILE.gif|FILE.mp4`` writes every
episode's frames (the environments' ``rgb_array`` images: the map, the path, the robot), ``--render``
shows them in a window.  Episode ``i`` is seeded as the run's own greedy evaluation seeds its ``i``-th
(``--seed``: the run's seed + :data:`~gridnav_ros.core.training.session.EVAL_SEED` by default), so the
same seed gives the same figures and the same video.
"""

from __future__ import annotations

import argparse
import contextlib
import json
from pathlib import Path
from typing import Any, Callable

import numpy as np

from .core.base.errors import ConfigError

EPISODES = 3
#: The --help epilog (test/test_cli.py parses each).
EXAMPLES = ("gridnav train --world maze25 --algo dyna_q --episodes 300 --out runs/maze25-dyna",
            "gridnav play runs/maze25-dyna --video maze25.gif",
            "gridnav play runs/maze25-dyna/q_table.npz --world maze25 --algo dyna_q --random-start --episodes 10")
VIDEO_SUFFIXES = (".gif", ".mp4")
WRITER_INSTALL = "pip install imageio==2.38.1 imageio-ffmpeg==0.8.1 (requirements.txt)"


def add_arguments(p: argparse.ArgumentParser) -> None:
    from .cli import _train_args

    p.add_argument("target", metavar="RUN_DIR|POLICY_FILE",
                   help="a run folder of gridnav train, or a policy file (then the world and --algo as train takes "
                        "them)")
    _train_args(p, run=False)
    p.conflict_handler = "resolve"          # play's --episodes and --seed in place of train's
    g = p.add_argument_group("play")
    g.add_argument("--episodes", type=int, default=EPISODES, help=f"episodes to play (default {EPISODES})")
    g.add_argument("--seed", type=int, help="episode i's world is seeded as the run's greedy evaluation seeds its "
                                            "i-th (default: the run's seed + 10000)")
    g.add_argument("--video", metavar="FILE.gif|FILE.mp4", help="write the episodes' frames as a video")
    g.add_argument("--render", action="store_true", help="show the episodes in a window (needs a display)")
    g.add_argument("--json", action="store_true", help="print the figures as one JSON line")


def play_config(args: argparse.Namespace):
    """The TrainConfig of the run to play, its ``policy`` the trained policy file (ConfigError: one line)."""
    from .cli import _overrides
    from .core.records.runlog import read_run_config
    from .core.training.config import make_config
    from .core.training.factory import check_policy_file, policy_file_name, uses_torch

    if args.policy:
        raise ConfigError("gridnav play takes the policy as its argument (RUN_DIR or POLICY_FILE), not --policy")
    overrides = {k: v for k, v in _overrides(args).items() if k not in ("episodes", "seed")}
    target = Path(args.target)
    if target.is_dir():
        if args.config:
            raise ConfigError(f"{target} is a run folder: it plays with its own config.json (--config is for a "
                              "policy file)")
        settings = dict(read_run_config(target), **overrides, workers=0)
        run = make_config(settings)
        if run.algo == "random":
            return run                  # uniform random actions: nothing learned, nothing to load
        policy = target / policy_file_name(run.algo, run.pg)
        if not policy.is_file():
            raise ConfigError(f"{target}: no {policy.name} there (a run writes its policy when it ends)")
    elif target.is_file():
        policy, settings = target, dict(overrides, workers=0)
    else:
        raise ConfigError(f"{target}: no such run folder or policy file")
    check_policy_file(str(policy))
    settings["policy"] = str(policy)
    if args.config:
        from .nodes.params import load_params_config

        cfg = load_params_config(args.config, settings)
    else:
        cfg = make_config(settings)
    if policy.suffix == ".pt" and not uses_torch(cfg.algo, cfg.pg):
        raise ConfigError(f"{policy} is a PyTorch policy (DQN's or a policy agent's): give its --algo, not "
                          f"{cfg.algo}")
    return cfg


def _greedy(agent, rng: np.random.Generator, n_actions: int | None) -> Callable[[np.ndarray], np.ndarray]:
    """Observations -> the agent's greedy actions (uniform random ones for ``random``, which has no agent)."""
    if agent is None:
        return lambda obs: rng.integers(n_actions, size=len(obs))
    if hasattr(agent, "greedy_obs"):
        return agent.greedy_obs
    table = agent.q_values()            # the scorer's greedy policy: the first best action
    return lambda obs: table[np.asarray(obs)].argmax(axis=1)


def _episode_pool(parts, cfg, seed: int, i: int, frames: bool):
    """Episode ``i``'s pool of one (ended episodes stay as they ended) and its frame function (None without)."""
    from .core.worlds.pool import WorldPool
    from .core.worlds.render import GridTrail

    if parts.kind == "arena":
        from .core.arena.pool import ArenaPool

        pool = ArenaPool(parts.arena, 1, seed=seed, continuous=bool(getattr(parts.agent, "continuous", False)),
                         autoreset=False)
        pool.arenas.seed([[seed, i]])           # as evaluate_arena seeds its arena i
        trail = pool.arenas.trail(int(parts.arena.size))      # the frames of ArenaEnv's rgb_array

        def arena_frame() -> np.ndarray:
            pool.arenas.follow(trail)
            return pool.arenas.render_rgb(0, trail)
        return pool, arena_frame if frames else None
    if parts.kind == "env":
        import gymnasium

        from .core.worlds.gym_env import make_gym_world

        world = make_gym_world(cfg.env, seed=seed + i, max_steps=cfg.max_steps,
                               **({"render_mode": "rgb_array"} if frames else {}))

        def env_frame() -> np.ndarray:
            try:
                return world.render()
            except gymnasium.error.DependencyNotInstalled as exc:
                raise ConfigError(f"{cfg.env} draws no frames here: {str(exc).splitlines()[0]}") from None
        return WorldPool([world], autoreset=False), env_frame if frames else None
    from .core.training.factory import build_world

    world = build_world(cfg, seed=seed + i)
    world.max_steps = parts.pool.worlds[0].max_steps        # as the agent's factory set it (a DQN preset's)
    grid = GridTrail(world)

    def grid_frame() -> np.ndarray:
        grid.add() if grid.path else grid.begin()
        return grid.image()
    return WorldPool([world], autoreset=False), grid_frame if frames else None


def play(cfg, episodes: int, seed: int, show: Callable[[np.ndarray], None] | None = None) -> dict[str, Any]:
    """Play ``episodes`` greedy episodes of ``cfg``'s policy (no learning); ``show`` gets every frame (after
    each reset and step).  Returns the figures: each episode's and their means.
    """
    from .core.training.factory import build_run
    from .core.training.loop import evaluate

    if episodes < 1:
        raise ConfigError(f"--episodes {episodes} must be at least 1")
    parts = build_run(cfg)
    parts.pool.close()
    scored = parts.kind != "arena" and hasattr(parts.pool.worlds[0], "optimal_steps")
    act = _greedy(parts.agent, np.random.default_rng([seed, 99]), parts.pool.n_actions)
    rows = []
    for i in range(episodes):
        pool, frame = _episode_pool(parts, cfg, seed, i, show is not None)
        starts: list = []

        def policy(obs):
            if not starts:
                starts.append(obs[0])           # where the episode began: the optimum is from there
            return act(obs)
        try:
            ev = evaluate(pool, policy, 1, on_step=None if frame is None else lambda _: show(frame()))
        finally:
            pool.close()
        rows.append({"episode": i + 1, "steps": int(ev["steps"][0]), "return": float(ev["returns"][0]),
                     "success": bool(ev["success"][0]),
                     "optimal_steps": parts.pool.worlds[0].optimal_steps(int(starts[0])) if scored else None})
    optimal = [r["optimal_steps"] for r in rows if r["optimal_steps"] is not None]
    return {"world": parts.name, "algo": cfg.algo, "seed": seed,
            "step_cap": parts.pool.max_steps if parts.pool.survival else None, "episodes": rows,
            "mean_steps": float(np.mean([r["steps"] for r in rows])),
            "mean_return": float(np.mean([r["return"] for r in rows])),
            "success_rate": float(np.mean([r["success"] for r in rows])),
            "mean_optimal_steps": float(np.mean(optimal)) if len(optimal) == len(rows) else None}


class Video:
    """Frames to ``path`` (GIF through Pillow, MP4 through imageio-ffmpeg), ``fps`` a second, written into a
    temporary file that replaces ``path`` when the ``stack`` given to :meth:`open` closes cleanly (else none).
    """

    def __init__(self, path: str, fps: float) -> None:
        self.path, self.fps, self.frames = Path(path), float(fps), 0
        self.gif = self.path.suffix.lower() == ".gif"
        if self.path.suffix.lower() not in VIDEO_SUFFIXES:
            raise ConfigError(f"--video {path}: choose a .gif or an .mp4 file")
        try:
            import imageio  # noqa: F401
            if not self.gif:
                import imageio_ffmpeg  # noqa: F401
        except ImportError as exc:
            raise ConfigError(f"--video needs {exc.name}, which is not installed: {WRITER_INSTALL}") from None

    def open(self, stack: contextlib.ExitStack) -> None:
        from .core.base.files import atomic_path

        tmp = stack.enter_context(atomic_path(self.path))
        if self.gif:
            import imageio.v3 as iio

            self._writer = iio.imopen(tmp, "w", plugin="pillow", extension=".gif")
        else:
            import imageio.v2 as iio2

            self._writer = iio2.get_writer(tmp, format="FFMPEG", mode="I", fps=self.fps, macro_block_size=2)
        stack.callback(self._writer.close)          # before the file replaces path (or is removed)

    def __call__(self, frame: np.ndarray) -> None:
        if self.gif:
            self._writer.write(frame, duration=1000.0 / self.fps, loop=0)
        else:
            self._writer.append_data(frame)
        self.frames += 1


def format_play(result: dict[str, Any]) -> str:
    """The episodes' table and their mean, beside the optimum where the world has one."""
    n, cap, opt = len(result["episodes"]), result["step_cap"], result["mean_optimal_steps"]
    won = "success" if cap is None else "survived"
    head = f"{result['world']} / {result['algo']}: {n} greedy episode{'s' * (n > 1)}, seed {result['seed']}"
    lines = [head + ("" if cap is None else f" (survived: {cap} steps without a collision)"),
             f"{'episode':>7}  {'steps':>6}  {'return':>10}  {won:>8}" + ("" if opt is None else "  optimal")]
    for r in result["episodes"]:
        lines.append(f"{r['episode']:>7}  {r['steps']:>6}  {r['return']:>10.3f}  {'yes' if r['success'] else 'no':>8}"
                     + ("" if opt is None else f"  {r['optimal_steps']:>7}"))
    lines.append(f"{'mean':>7}  {result['mean_steps']:>6.1f}  {result['mean_return']:>10.3f}  "
                 f"{result['success_rate']:>8.0%}" + ("" if opt is None else f"  {opt:>7.1f}"))
    return "\n".join(lines)


def _fps(cfg) -> float:
    """Frames a second: the environments' ``render_fps`` (grids 4, the arena 20; a Gymnasium id its own)."""
    from .core.training.factory import run_kind

    kind = run_kind(cfg)
    if kind == "env":
        import gymnasium

        from .core.worlds.gym_env import gym_spec

        env = gymnasium.make(gym_spec(cfg.env)[1].id)
        env.close()
        return float(env.metadata.get("render_fps") or 30)
    return 20.0 if kind == "arena" else 4.0


def run_cli(args: argparse.Namespace) -> int:
    from .core.training.session import EVAL_SEED

    cfg = play_config(args)
    fps = _fps(cfg)
    video = Video(args.video, fps) if args.video else None
    sinks: list[Callable[[np.ndarray], None]] = []
    with contextlib.ExitStack() as stack:
        if args.render:
            from .core.worlds.render import LiveView

            view = LiveView(f"gridnav play {args.target}", fps)
            stack.callback(view.close)
            sinks.append(view.show)
        if video is not None:
            video.open(stack)
            sinks.append(video)

        def show(frame: np.ndarray) -> None:
            for sink in sinks:
                sink(frame)
        seed = EVAL_SEED + cfg.seed if args.seed is None else args.seed
        result = play(cfg, args.episodes, seed, show if sinks else None)
    if video is not None:
        result["video"] = {"path": str(video.path), "frames": video.frames, "fps": fps}
    if args.json:
        print(json.dumps(result, separators=(",", ":")))
    else:
        print(format_play(result))
        if video is not None:
            print(f"video: {video.path} ({video.frames} frames, {fps:g} a second)")
    return 0
