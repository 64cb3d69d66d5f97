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

"""TD3 and SAC (gridnav_ros.core.agents.pg.offpolicy) on Pendulum-v1 at smoke size (torch, CPU, no ROS)."""

from __future__ import annotations

import numpy as np
import pytest

torch = pytest.importorskip("torch")
pytest.importorskip("gymnasium")

from gridnav_ros.cli import main  # noqa: E402
from gridnav_ros.core.agents.pg import ActionSpec, make_pg_config  # noqa: E402
from gridnav_ros.core.agents.pg.offpolicy import OffPolicyAgent  # noqa: E402
from gridnav_ros.core.base.errors import ConfigError  # noqa: E402
from gridnav_ros.core.records.runlog import read_records  # noqa: E402
from gridnav_ros.core.training.config import make_config  # noqa: E402
from gridnav_ros.core.training.session import run_training  # noqa: E402
from resume_harness import cut_and_resume, records  # noqa: E402

#: small networks and minibatches: a Pendulum run of a few thousand steps takes seconds
SMOKE = {"hidden": [64, 64], "batch_size": 64, "lr": 1e-3, "learning_starts": 200, "gamma": 0.98, "buffer_size": 20_000}


def _cfg(tmp_path, name, algo, episodes, **pg):
    return make_config({"env": "Pendulum-v1", "algo": algo, "seed": 3, "episodes": episodes, "plot": False,
                        "eval_episodes": 10, "pg": {**SMOKE, **pg}, "run_dir": str(tmp_path / name)})


@pytest.mark.parametrize("algo, options, fragment", [
    ("td3", {"tau": 0}, "tau=0"),
    ("td3", {"tau": 1.5}, "tau=1.5"),
    ("td3", {"policy_delay": 0}, "policy_delay=0"),
    ("td3", {"noise_clip": -1}, "noise_clip=-1"),
    ("td3", {"buffer_size": 0}, "buffer_size=0"),
    ("sac", {"ent_coef": 0}, "ent_coef=0"),
    ("sac", {"gradient_steps": 0}, "gradient_steps=0"),
    ("sac", {"learning_starts": -5}, "learning_starts=-5"),
])
def test_bad_options_name_the_value(algo, options, fragment):
    with pytest.raises(ConfigError, match=fragment) as err:
        make_pg_config(algo, options)
    assert "\n" not in str(err.value)


@pytest.mark.parametrize("argv, fragment", [
    (["--env", "CartPole-v1", "--algo", "td3"], "algorithm 'td3' learns continuous actions"),
    (["--world", "grid4", "--algo", "sac"], "algorithm 'sac' learns continuous actions"),
    (["--env", "Pendulum-v1", "--algo", "sac", "--pg", "tau=2"], "tau=2"),
])
def test_cli_refusals_are_one_line_exit_2(tmp_path, capsys, argv, fragment):
    assert main(["train", "--no-progress", "--episodes", "2", "--out", str(tmp_path / "r")] + argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("gridnav: error:") and fragment in err[0], err
    assert not (tmp_path / "r").exists()


def test_actions_stay_in_bounds_and_soft_targets_follow_tau():
    c = make_pg_config("td3", {**SMOKE, "learning_starts": 4, "batch_size": 4, "tau": 0.25, "policy_delay": 1})
    agent = OffPolicyAgent(3, ActionSpec(low=(-2.0, 0.0), high=(2.0, 1.0)), c, seed=1, num_envs=2)
    rng = np.random.default_rng(0)
    for _ in range(3):
        a = agent.act_batch(rng.normal(size=(2, 3)))
        assert a.shape == (2, 2) and np.all(a >= [-2.0, 0.0]) and np.all(a <= [2.0, 1.0])
        target = [t.clone() for t, _ in agent.targets]
        agent.observe_batch([0.0, 1.0], rng.normal(size=(2, 3)), [False, True], [False, False])
    for (t, online), before in zip(agent.targets, target):     # the last step updated: θ' ← ¾θ' + ¼θ
        assert torch.allclose(t, 0.75 * before + 0.25 * online)
    assert agent.updates == 2 and len(agent.buffer) == 6


@pytest.mark.slow
@pytest.mark.parametrize("algo", ["td3", "sac"])
def test_same_seed_same_curve_and_learns_pendulum_a_bit(tmp_path, algo, episodes=25):
    """5,000 steps: the greedy policy's mean return over 10 evaluation episodes beats a
    random policy's (about -1,200 on Pendulum) by a margin; a shorter run of the same seed repeats its records.
    """
    curves = []
    for name in ("a", "b"):
        summary, agent, _ = run_training(_cfg(tmp_path, name, algo, episodes if name == "a" else 4))
        curves.append([(r["steps"], r["return"]) for r in read_records(tmp_path / name / "episodes.jsonl")])
        if name == "a":
            assert agent.steps == 200 * episodes and agent.updates == agent.steps - SMOKE["learning_starts"] + 1
            assert summary["eval"]["mean_return"] > -900, summary["eval"]
    assert curves[1] == curves[0][:4]


@pytest.mark.parametrize("algo", ["td3", "sac"])
def test_a_resumed_run_is_the_uninterrupted_run(tmp_path, algo):
    """The run checkpoint holds the weights, targets, optimizers, the replay ring and its stores, the counters
    and the generator: cut and resumed, every record repeats, and so do the final weights.
    """
    cfg = dict(env="Pendulum-v1", algo=algo, seed=4, episodes=8, max_steps=30, plot=False, eval_episodes=2,
               pg={"hidden": [16], "batch_size": 16, "learning_starts": 40, "buffer_size": 100})
    _, straight, _ = run_training(make_config(cfg, {"run_dir": str(tmp_path / "straight")}), checkpoint_every=3)

    summary, resumed, _ = cut_and_resume(cfg, tmp_path / "cut", at=5, every=3)      # the checkpoint is at 3
    assert records(tmp_path / "cut") == records(tmp_path / "straight")
    assert summary["resumed_from"] == 3 and summary["episodes"] == 8
    assert len(straight.buffer) == 100 and straight.updates > 100         # the ring wrapped before the end
    for key, value in straight.net.state_dict().items():
        assert torch.equal(value, resumed.net.state_dict()[key]), key
