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

"""Where an agent node's policy and checkpoint go, and writing them, for every world (no rclpy).

:class:`PolicyStore` keeps the run folder the trainer announces on the latched ``trainer/run_dir``.
The policy: ``policy_out``, else ``<run folder>/policy.pt`` (``q_table.npz``, ``actor_critic.npz``:
:func:`~gridnav_ros.core.training.factory.policy_file_name`), else ``runs/policy-<world>-<algorithm>-s<seed>.<ext>``.
The checkpoint a kill may leave: ``checkpoint.npz`` (``.pt``) in the run folder, else
``<policy>.checkpoint.npz``; removed when the run is complete.  The trainer's message can come late:
a run that may resume waits ``RUN_DIR_GRACE_S`` for it (``RUN_DIR_WAIT_S`` with a trainer seen on the
topic), and a finished run's policy is saved when it comes, or after ``RUN_DIR_GRACE_S``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from ..core.base.errors import ConfigError
from ..core.training.config import TrainConfig
from ..core.training.factory import checkpoint_file_name, policy_file_name

RUN_DIR_GRACE_S = 3.0   # no trainer seen this long after the map and goal: none will announce a run folder
RUN_DIR_WAIT_S = 30.0   # a trainer is seen on trainer/run_dir: wait this long for its (latched) message


class PolicyStore:
    """The run folder, the policy and checkpoint paths, and writing them (see the module docstring)."""

    def __init__(self, params: dict[str, Any], cfg: TrainConfig, port) -> None:
        self.p, self.cfg, self.port = params, cfg, port
        self.run_dir: str | None = None
        self.save_due: float | None = None     # a finished run's save waits for the run folder until then
        self.decided = False                   # whether to resume is decided (once, before the first episode)
        self.resume_path: Path | None = None   # the checkpoint to load when the learner is built
        self._saved: tuple[int, Path] | None = None

    def on_run_dir(self, path: str) -> None:
        if path != self.run_dir:
            self.port.log("info", f"trainer's run folder: {path}")
        self.run_dir = path

    def policy_path(self) -> Path:
        p = self.p
        if p["policy_out"]:
            return Path(p["policy_out"])
        name = policy_file_name(p["algorithm"], self.cfg.pg)
        if self.run_dir:
            return Path(self.run_dir) / name
        return Path("runs") / (f"policy-{Path(p['world'] or 'map').stem}-{p['algorithm']}-s{p['seed']}"
                               f"{Path(name).suffix}")

    def checkpoint_path(self) -> Path:
        policy = self.policy_path()
        name = checkpoint_file_name(self.p["algorithm"], self.cfg.pg)
        if self.run_dir and not self.p["policy_out"]:
            return policy.with_name(name)
        return policy.with_name(f"{policy.stem}.{name}")

    # ---------------------------------------------------------- resuming
    def decide_resume(self, now: float, since: float) -> bool:
        """Before the first episode: False while a trainer's run folder (and a checkpoint in it) may
        still come (waited for since ``since``); then :attr:`resume_path` is the checkpoint to load, or None.
        """
        if self.decided:
            return True
        p = self.p
        wanted = p["mode"] == "train" and p["resume"] and p["checkpoint_every"] > 0
        if wanted and not p["policy_out"] and self.run_dir is None:
            # a trainer that is seen already is waited for longer (a busy machine can deliver its message late)
            waited = now - since
            if waited < RUN_DIR_GRACE_S or (waited < RUN_DIR_WAIT_S and self.port.trainer_seen()):
                return False
            if waited >= RUN_DIR_WAIT_S:
                self.port.log("warning", f"a trainer publishes trainer/run_dir but no run folder came in "
                                         f"{RUN_DIR_WAIT_S:.0f} s: starting without looking for a checkpoint")
        self.decided = True
        path = self.checkpoint_path()
        if wanted and path.is_file():
            self.resume_path = path
        return True

    def resume(self, agent, world) -> int:
        """Load the checkpoint a killed run left into ``agent`` and ``world``'s generator (once); the
        episodes it holds.  A ConfigError (one line) if it cannot be.
        """
        from ..core.agents.checkpoint import load_checkpoint, set_generator_state

        path, self.resume_path = self.resume_path, None
        try:
            done, world_rng = load_checkpoint(path, agent)
            if world_rng is not None:
                set_generator_state(world.np_random, world_rng)
        except ConfigError as exc:
            raise ConfigError(f"cannot resume: {exc} (remove it, or set resume:=false to start over)") from None
        eps = f"ε {agent.schedule(done):.3g}; " if hasattr(agent, "schedule") else ""
        self.port.log("warning", f"resuming a killed run from {path}: {done} episodes done, "
                                 f"{eps}episode {done + 1} is next")
        return done

    def checkpoint(self, agent, world, episode: int) -> None:
        """Write ``agent``'s state after ``episode`` episodes (train mode, an agent that resumes exactly)."""
        from ..core.agents.checkpoint import resumable, save_checkpoint

        if not (self.p["mode"] == "train" and self.p["checkpoint_every"] and resumable(agent)):
            return
        try:
            save_checkpoint(self.checkpoint_path(), agent, world.np_random.bit_generator.state, episode)
        except OSError as exc:
            self.port.log("error", f"cannot write the checkpoint {self.checkpoint_path()}: {exc}", 30.0)

    # ------------------------------------------------------------ saving
    def defer(self, now: float) -> bool:
        """A finished run: whether its save waits (up to ``RUN_DIR_GRACE_S``) for a trainer's run folder."""
        if self.p["policy_out"] or self.run_dir is not None:
            return False
        self.save_due = now + RUN_DIR_GRACE_S
        return True

    def due(self, now: float) -> bool:
        """Whether a deferred save is due: the run folder came, or the grace period is over."""
        return self.save_due is not None and (self.run_dir is not None or now >= self.save_due)

    def save(self, agent, episode: int, done: bool = False, others: dict | None = None) -> Path | None:
        """Write ``agent``'s policy atomically (and ``others``, ``{goal cell: agent}``, beside it);
        its path, or None: nothing to write yet (or it failed).  ``done``: the run is complete,
        its checkpoint is removed.
        """
        if agent is None:
            return None
        self.save_due = None
        path = self.policy_path()
        if done:
            try:
                self.checkpoint_path().unlink(missing_ok=True)
            except OSError:
                pass
        if self._saved == (episode, path):
            return path             # nothing learned since the last save
        try:
            agent.save(path)
            for goal, other in (others or {}).items():
                if other is not agent:
                    other.save(path.with_name(f"{path.stem}-goal{goal[0]}_{goal[1]}{path.suffix}"))
        except OSError as exc:
            self.port.log("error", f"cannot save the policy to {path}: {exc}")
            return None
        self._saved = (episode, path)
        self.port.log("info", f"policy saved to {path}")
        self.port.policy_saved(str(path.resolve()), episode)
        return path
