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

"""The ``gridnav`` entry point: run folder, --json, config files and bad input."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

from gridnav_ros.cli import main

REPO = Path(__file__).resolve().parents[1]
JSON_KEYS = {"world", "algo", "seed", "episodes", "convergence_episode", "success_rate",
             "max_return", "greedy_steps", "optimal_steps", "wall_time_s"}


def test_train_writes_the_run_folder_and_json(tmp_path, capsys):
    rc = main(["train", "--world", "grid4", "--algo", "dyna_q", "--planning-steps", "10",
               "--episodes", "40", "--seed", "3", "--out", str(tmp_path / "run"), "--json",
               "--no-progress"])
    assert rc == 0
    out = capsys.readouterr().out.strip().splitlines()
    assert len(out) == 1
    summary = json.loads(out[0])
    assert JSON_KEYS <= summary.keys()
    assert summary["world"] == "grid4" and summary["episodes"] == 40
    assert summary["greedy_steps"] == summary["optimal_steps"] == 6
    run = tmp_path / "run"
    for name in ("episodes.jsonl", "episodes.csv", "summary.json", "curves.png", "q_table.npz",
                 "config.json"):
        assert (run / name).is_file(), name
    lines = (run / "episodes.jsonl").read_text().splitlines()
    assert len(lines) == 40 and json.loads(lines[0])["episode"] == 1
    assert len((run / "episodes.csv").read_text().splitlines()) == 41
    assert json.loads((run / "summary.json").read_text())["seed"] == 3


def test_same_seed_same_jsonl(tmp_path):
    args = ["train", "--world", "windy5", "--algo", "q_learning", "--episodes", "30", "--seed", "9",
            "--no-progress", "--json"]
    for name in ("a", "b"):
        assert main(args + ["--out", str(tmp_path / name)]) == 0

    def curve(name):
        return [(r["steps"], r["return"]) for r in
                map(json.loads, (tmp_path / name / "episodes.jsonl").read_text().splitlines())]
    assert curve("a") == curve("b")


def test_config_file_and_flags_override(tmp_path, capsys):
    cfg = tmp_path / "c.yaml"
    cfg.write_text("world: grid3\nalgo: sarsa\nepisodes: 7\nalpha: 0.4\n")
    assert main(["train", "--config", str(cfg), "--episodes", "5", "--json", "--no-progress",
                 "--out", str(tmp_path / "r")]) == 0
    s = json.loads(capsys.readouterr().out)
    assert (s["world"], s["algo"], s["episodes"]) == ("grid3", "sarsa", 5)
    ros = tmp_path / "ros.yaml"
    ros.write_text("agent_node:\n  ros__parameters:\n    algorithm: q_learning\n    episodes: 3\n    world: grid3\n")
    assert main(["train", "--config", str(ros), "--json", "--no-progress", "--out", str(tmp_path / "r2")]) == 0
    assert json.loads(capsys.readouterr().out)["algo"] == "q_learning"


BAD = [
    (["--world", "nowhere"], "unknown world 'nowhere'"),
    (["--algo", "trpo"], "unknown algorithm 'trpo'"),
    (["--reward", "shiny"], "unknown reward 'shiny'"),
    (["--alpha", "0"], "alpha=0.0 is outside (0.0, 1.0]"),
    (["--alpha", "1.5"], "alpha=1.5"),
    (["--gamma", "1.1"], "gamma=1.1"),
    (["--epsilon", "-0.1"], "epsilon=-0.1"),
    (["--planning-steps", "-1"], "planning_steps=-1"),
    (["--episodes", "abc"], "episodes='abc' must be an integer"),
]


@pytest.mark.parametrize("args, message", BAD)
def test_bad_flags_one_line_exit_2(args, message, tmp_path):
    proc = subprocess.run([sys.executable, "-m", "gridnav_ros", "train", "--no-progress",
                           "--out", str(tmp_path / "r"), *args],
                          capture_output=True, text=True, cwd=REPO)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and message in lines[0], proc.stderr
    assert "Traceback" not in proc.stderr


def test_bad_options_are_refused_before_the_run_folder_is_made(tmp_path, capsys):
    for args, message in [(["--algo", "dqn", "--dqn", "lrr=1"], "unknown DQN option 'lrr'"),
                          (["--dqn-preset", "nope"], "unknown DQN preset 'nope'"),
                          (["--algo", "ppo", "--pg-preset", "atari"], "unknown pg preset 'atari'"),
                          (["--world", "arena", "--arena", "colour=3"], "unknown arena parameter 'colour'"),
                          (["--arena", "radius=6"], "arena is a setting of the arena worlds"),
                          (["--world", "arena", "--arena", "max_frames=1e12"], "max_frames=1000000000000 must be at"),
                          (["--world", "arena", "--arena", "image_size=100000"], "image_size=100000 must be at most"),
                          (["--world", "arena", "--arena", "beams=100000000"], "beams=100000000 must be at most 3600"),
                          (["--robot", "ssmr", "--heading-bins", "1000000000"], "heading_bins=1000000000 must lie in"),
                          (["--algo", "dqn", "--dqn", "gradient_steps=1e12"], "gradient_steps=1000000000000 must be"),
                          (["--algo", "ppo", "--pg", "epochs=1e12"], "epochs=1000000000000 must be at most"),
                          (["--algo", "dqn", "--dqn", "threads=100000"], "threads=100000 must be at most 1,024"),
                          (["--algo", "ppo", "--pg", "threads=100000"], "threads=100000 must be at most 1,024"),
                          (["--env", "CartPole-v1", "--algo", "ppo", "--eval-episodes", "100000"],
                           "eval_episodes=100000 is more than 1024")]:
        assert main(["train", "--no-progress", "--out", str(tmp_path / "r"), *args]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and message in err[0], (args, err)
        assert not (tmp_path / "r").exists()


def test_flags_given_are_applied_at_any_value():
    from gridnav_ros.cli import _overrides, build_parser
    from gridnav_ros.core.training.config import make_config

    def cfg(*argv):
        return make_config(_overrides(build_parser(["train"]).parse_args(["train", *argv])))

    assert cfg("--algo", "dqn").dqn_config.gamma == 0.95                     # unset: the preset's
    assert cfg("--algo", "dqn", "--gamma", "0.9").dqn_config.gamma == 0.9     # set: applied (ignored before)
    assert cfg("--algorithm", "ppo", "--gamma", "0.9").pg_config.gamma == 0.9
    c = cfg("--algo", "dqn", "--dqn-preset", "thesis", "--dqn", "lr=5e-4", "--start", "1", "2", "--no-plot")
    assert (c.dqn_config.preset, c.dqn_config.lr, c.start, c.plot) == ("thesis", 5e-4, (1, 2), False)


def test_train_help_lists_what_the_code_defines(capsys):
    from gridnav_ros.core.agents.dqn.presets import PRESETS as DQN_PRESETS
    from gridnav_ros.core.agents.pg.presets import PRESETS as PG_PRESETS
    from gridnav_ros.core.base.algorithms import ALGORITHMS
    from gridnav_ros.core.worlds.registry import WORLD_NAMES
    from gridnav_ros.core.worlds.rewards import REWARD_NAMES

    with pytest.raises(SystemExit):
        main(["train", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    for names in (DQN_PRESETS, PG_PRESETS, ALGORITHMS, REWARD_NAMES, WORLD_NAMES):
        assert " | ".join(names) in text, names
    assert "--algo ALGO, --algorithm ALGO" in text and "(default: dyna_q)" in text
    assert "(default: the algorithm's own: 0.8, sarsa 0.3)" in text


@pytest.mark.parametrize("text, message", [
    ("S.x\n..G\n", "unknown character 'x'"),
    ("S..\n.G\n", "ragged rows"),
    ("...\n..G\n", "no start"),
    ("S..\n...\n", "no goal"),
    ("S#.\n##G\n", "goal (1, 2) is unreachable"),
])
def test_bad_maps_exit_2(tmp_path, capsys, text, message):
    path = tmp_path / "m.txt"
    path.write_text(text)
    assert main(["train", "--world", str(path), "--no-progress", "--out", str(tmp_path / "r")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0]


@pytest.mark.parametrize("line", ["start: [0, 0, 0]", "start: [a, b]", "occupied_thresh: x"])
def test_bad_map_server_yaml_exits_2(tmp_path, capsys, line):
    key = line.split(":")[0]
    path = tmp_path / "bad.yaml"
    path.write_text(f"image: {REPO / 'maps' / 'maze25.pgm'}\nresolution: 0.16\norigin: [0.0, 0.0, 0.0]\n"
                    + "".join(f"{k}\n" for k in ("start: [10, 20]", "goal: [1, 5]") if not k.startswith(key))
                    + f"{line}\n")
    assert main(["train", "--world", str(path), "--no-progress", "--out", str(tmp_path / "r")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and f"map YAML {str(path)!r} {key}" in err[0], err


def test_a_structurally_wrong_policy_or_checkpoint_exits_2(tmp_path, capsys):
    torch = pytest.importorskip("torch")
    run = tmp_path / "run"
    args = ["train", "--world", "grid3", "--algo", "dqn", "--no-progress", "--no-plot"]
    assert main([*args, "--episodes", "2", "--checkpoint-every", "1", "--out", str(run)]) == 0
    state = torch.load(run / "checkpoint.pt", weights_only=True)
    del state["counters"]
    torch.save(state, run / "checkpoint.pt")
    capsys.readouterr()
    for argv in ([*args, "--policy", str(run / "checkpoint.pt"), "--out", str(tmp_path / "r")],
                 ["train", "--resume", str(run), "--episodes", "4", "--no-progress"]):
        assert main(argv) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert err == [f"gridnav: error: checkpoint {str(run / 'checkpoint.pt')!r} lacks 'counters'"], err


NO_TORCH = "import sys; sys.modules['torch'] = None; from gridnav_ros.cli import main; sys.exit(main(sys.argv[1:]))"


@pytest.mark.parametrize("args", [["--algo", "dqn"], ["--algo", "ppo", "--env", "CartPole-v1"],
                                  ["--world", "arena", "--algo", "a2c"]])
def test_a_torch_agent_without_torch_is_one_line(tmp_path, args):
    """Without PyTorch (a ROS install with only the tabular agents), a network agent is refused in one
    line naming the install command, before the run folder is made; the tabular agents still run.
    """
    proc = subprocess.run([sys.executable, "-c", NO_TORCH, "train", "--no-progress", "--episodes", "2",
                           "--out", str(tmp_path / "r"), *args], capture_output=True, text=True, cwd=REPO)
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "torch is not installed: pip install torch==" in lines[0], proc.stderr
    assert not (tmp_path / "r").exists()
    proc = subprocess.run([sys.executable, "-c", NO_TORCH, "train", "--no-progress", "--episodes", "2",
                           "--algo", "actor_critic", "--pg", "network=tabular", "--out", str(tmp_path / "t")],
                          capture_output=True, text=True, cwd=REPO)
    assert proc.returncode == 0, proc.stderr


def test_bad_config_file(tmp_path, capsys):
    cfg = tmp_path / "c.yaml"
    cfg.write_text("wrld: grid3\n")
    assert main(["train", "--config", str(cfg), "--no-progress"]) == 2
    assert "unknown setting 'wrld'" in capsys.readouterr().err
    cfg.write_text("episodes: [1, 2\n")
    assert main(["train", "--config", str(cfg), "--no-progress"]) == 2
    assert "not valid YAML" in capsys.readouterr().err


def test_worlds_lists_every_builtin(capsys):
    from gridnav_ros.core.worlds.registry import WORLD_NAMES

    assert main(["worlds"]) == 0
    out = capsys.readouterr().out
    for name in WORLD_NAMES:
        assert name in out
    assert "\narena " in out and "\narena_random " in out        # seed 004's arenas


def _epilogs() -> dict[str, list[str]]:
    """Each gridnav subcommand's --help examples (its epilog's lines)."""
    from gridnav_ros.cli import build_parser

    sub = next(a for a in build_parser([])._actions if a.choices and hasattr(a, "add_parser"))
    return {name: [line.strip() for line in (p.epilog or "").splitlines()[1:]] for name, p in sub.choices.items()}


def _fast(words: list[str]) -> bool:
    """Whether an example runs in seconds here (the others are parsed only: long runs, or inputs they assume)."""
    if words[:2] == ["gridnav", "train"]:
        import importlib.util

        return "--env" not in words or all(importlib.util.find_spec(m) for m in ("torch", "gymnasium"))
    return words[1:] in (["worlds"], ["experiment", "list"]) or words[1] == "sweep" and "--dry-run" in words


def test_every_subcommand_ends_its_help_with_examples_that_work(tmp_path, monkeypatch, capsys):
    """Two or three examples per subcommand; each parses with its program's parser, and the quick ones run
    (train at smoke size) from the repository's root, as written.
    """
    import shlex

    from gridnav_ros import launcher
    from gridnav_ros.cli import build_parser

    examples = _epilogs()
    assert set(examples) >= {"train", "worlds", "experiment", "sweep", "compare", "bag", "play"}
    monkeypatch.chdir(REPO)
    for name, lines in examples.items():
        named = {line.split()[1] for line in lines}     # an alias (eval) shows the examples of its command (play)
        assert 2 <= len(lines) <= 3 and (name in named or any(examples[n] == lines for n in named)), (name, lines)
        for n, line in enumerate(lines):
            words = shlex.split(line)
            if words[0] == "gridnav_launch":
                launcher.build_parser().parse_args(words[1:])
                continue
            assert words[0] == "gridnav", line
            build_parser(words[1:]).parse_args(words[1:])
            if _fast(words):
                smoke = ["--episodes", "3", "--total-timesteps", "300", "--eval-episodes", "2", "--no-progress",
                         "--out", str(tmp_path / f"{name}{n}")] if words[1] == "train" else []
                assert main(words[1:] + smoke) == 0, line
    capsys.readouterr()
