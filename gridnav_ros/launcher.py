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

"""``gridnav_launch``: start sim_node, agent_node and trainer_node from one YAML file.

The stand-in for ``ros2 launch gridnav_ros train.launch.py`` where the
``launch`` package is not installed (PyPI wheels)::

    python -m gridnav_ros.launcher --config config/train.yaml --world grid4 --episodes 20
    gridnav_launch --algo q_learning --seed 3 --out runs/q3 --set agent_node.alpha=0.5

It checks the parameters file against every node's declared parameters (a bad
value or an unknown key: one line, exit 2), writes the merged file to a
temporary folder, leases a ROS_DOMAIN_ID (``--domain-id``, else an exported
``ROS_DOMAIN_ID`` unless another gridnav run holds it, else a free one) with
``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``, starts the three nodes
(``sys.executable -m gridnav_ros.entry <node>``), prints each /episode_stats
JSON line as the trainer reports it, and when the trainer exits stops the
other two with SIGINT and exits with the trainer's status.  A node that dies
first stops the run with that node's status.

``--record DIR`` also records a rosbag2 bag (MCAP) of the run into the new
folder DIR with ``recorder_node`` (:mod:`gridnav_ros.nodes.recorder_node`):
the recorder starts first, and the agent begins only once the recorder records
the loop's topics (its ``recorder_wait``, as with ``record:=DIR`` of the launch
files), so a lock-step run is in the bag from its first command; the recorder is
stopped last, after the trainer, agent and sim, and one that fails stops nothing.
``--rviz [FILE]`` starts ``rviz2 -d FILE`` (default: the package's
``rviz/gridnav.rviz``) beside the nodes and stops it at the end.
"""

from __future__ import annotations

import argparse
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path
from typing import Any, Sequence

from .core.base.errors import ConfigError
from .nodes.params import ALIASES, NODES, SHARED, check_params, read_params_file, train_config

EXIT_USAGE = 2
STOP_GRACE_S = 5.0
RECORDER_GRACE_S = 15.0     # the recorder writes what still arrives (drain_timeout), then closes the bag
RECORDER_WAIT_S = 60.0      # recording: the agent's recorder_wait (it starts anyway after that)
#: recording: the topics the recorder must record before the agent starts -- the loop's volatile ones and
#: the stats (the latched /map and /goal_pose come whenever it subscribes)
READY_TOPICS = ("/odom", "/cmd_vel", "/episode_stats")


class _Parser(argparse.ArgumentParser):
    """argparse, but a usage error is one line and exit status 2."""

    def error(self, message: str):  # noqa: D401 - argparse API
        self.exit(EXIT_USAGE, f"{self.prog}: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    from .core.base.algorithms import ALGORITHMS
    from .nodes.params import sim_specs

    choices = {s.name: " | ".join(s.choices) for s in sim_specs()}
    p = _Parser(prog="gridnav_launch", description=__doc__.split("\n")[0])
    p.add_argument("--config", help="ROS parameters file (default: the package's config/train.yaml)")
    p.add_argument("--world", help="built-in world or map file (all nodes)")
    p.add_argument("--episodes", type=int, help="episodes to train (agent and trainer)")
    p.add_argument("--algo", help=" | ".join(ALGORITHMS))
    p.add_argument("--seed", type=int)
    p.add_argument("--robot", help=choices["robot"])
    p.add_argument("--stepping", help=choices["stepping"])
    p.add_argument("--out", help="run folder (default: runs/<world>-<algo>-s<seed>-<time>)")
    p.add_argument("--set", action="append", default=[], metavar="[NODE.]KEY=VALUE",
                   help="one more parameter, YAML-typed; without NODE it goes to every node "
                        "(e.g. --set control_period=0.5 --set agent_node.alpha=0.5)")
    p.add_argument("--use-sim-time", choices=("true", "false"),
                   help="agent_node follows sim_node's /clock (default: the file's, else true, "
                        "as in train.launch.py)")
    p.add_argument("--domain-id", type=int, help="ROS_DOMAIN_ID (default: the exported ROS_DOMAIN_ID, refused "
                                                 "while another gridnav run holds it; else a free one)")
    p.add_argument("--quiet", action="store_true", help="nodes log warnings and errors only")
    p.add_argument("--timeout", type=float, default=0.0,
                   help="stop everything and exit 1 after this many seconds (default: no limit)")
    p.add_argument("--record", metavar="DIR",
                   help="record a rosbag2 bag (MCAP) of /episode_stats, /odom, /cmd_vel, /map, /goal_pose and "
                        "the visualisation topics into the new folder DIR (gridnav bag summary DIR)")
    p.add_argument("--rviz", nargs="?", const="", metavar="FILE",
                   help="start rviz2 -d FILE beside the nodes (default FILE: the package's rviz/gridnav.rviz); "
                        "needs rviz2 on PATH (a sourced ROS 2 install)")
    return p


# ------------------------------------------------------------- parameters

def _package_file(*parts: str) -> Path | None:
    """``share/gridnav_ros/<parts>`` of the installed package, else the source tree's; None if neither."""
    try:
        from ament_index_python.packages import get_package_share_directory

        share = Path(get_package_share_directory("gridnav_ros")).joinpath(*parts)
        if share.is_file():
            return share
    except Exception:  # noqa: BLE001 - not installed, no AMENT_PREFIX_PATH: use the source tree
        pass
    src = Path(__file__).resolve().parent.parent.joinpath(*parts)
    return src if src.is_file() else None


def default_config() -> Path:
    """The package's config/train.yaml: the installed share folder, else the source tree."""
    path = _package_file("config", "train.yaml")
    if path is None:
        raise ConfigError("no --config given and no config/train.yaml found")
    return path


def rviz_config() -> Path:
    """The package's rviz/gridnav.rviz: the installed share folder, else the source tree."""
    path = _package_file("rviz", "gridnav.rviz")
    if path is not None:
        return path
    raise ConfigError("--rviz: no rviz/gridnav.rviz found (installed share folder or source tree); "
                      "name a file: --rviz FILE")


def launch_extras(record: str, use_rviz, use_sim_time) -> list:
    """The launch files' optional actions: recorder_node for ``record:=DIR`` (the folder checked
    first: one line if it cannot hold a new bag), rviz2 with the package's layout for ``use_rviz:=true``.
    """
    from launch_ros.actions import Node

    actions = []
    if record:
        from .bag import check_record_dir

        actions.append(Node(package="gridnav_ros", executable="recorder_node", name="recorder_node",
                            output="screen", parameters=[{"bag": str(check_record_dir(record)),
                                                          "ready_topics": ",".join(READY_TOPICS)}]))
    if use_rviz:
        actions.append(Node(package="rviz2", executable="rviz2", name="rviz2", arguments=["-d", str(rviz_config())],
                            parameters=[{"use_sim_time": bool(use_sim_time)}]))
    return actions


def launch_stops(trainer, finished: str, *needed) -> list:
    """The launch files' shutdown rules, gridnav_launch's: the launch ends when ``trainer`` exits (``finished``: why),
    or when one of the ``needed`` nodes (sim_node, agent_node: the run cannot go on without it) exits first,
    the reason naming it and its exit status.
    """
    from launch.actions import EmitEvent, RegisterEventHandler
    from launch.event_handlers import OnProcessExit
    from launch.events import Shutdown

    def gone(event, context):
        if context.is_shutdown:         # stopping already: its exit is part of that
            return None
        return [EmitEvent(event=Shutdown(reason=f"{event.action.name} exited with status {event.returncode}"))]

    return [RegisterEventHandler(OnProcessExit(target_action=trainer,
                                               on_exit=[EmitEvent(event=Shutdown(reason=finished))]))] + [
        RegisterEventHandler(OnProcessExit(target_action=node, on_exit=gone)) for node in needed]


def rviz_command(config: str, use_sim_time: bool) -> list[str]:
    """``rviz2 -d FILE`` (on the agent's clock); ConfigError if rviz2 is not on PATH or FILE is missing."""
    exe = shutil.which("rviz2")
    if exe is None:
        raise ConfigError("--rviz: rviz2 is not on PATH (source a ROS 2 install that has RViz, or run "
                          "ros2 launch gridnav_ros train.launch.py use_rviz:=true)")
    path = Path(config) if config else rviz_config()
    if not path.is_file():
        raise ConfigError(f"--rviz: {str(path)!r} is not a file")
    return [exe, "-d", str(path.absolute()), "--ros-args", "-p", f"use_sim_time:={str(use_sim_time).lower()}"]


def recording_params(record) -> dict[str, dict[str, Any]]:
    """The nodes' parameters when a recorder records the run (``record``: its folder, or '' / None: none), by
    node: agent_node's first episode waits for the recorder's recorder/ready and its first /cmd_vel to reach
    the recorder, sim_node's first lock-step reset for its /odom to reach it, so that the bag holds the run
    from its start.
    """
    if not record:
        return {}
    return {node: {"recorder_wait": RECORDER_WAIT_S} for node in ("agent_node", "sim_node")}


def recorder_command(bag: Path, folder: Path, quiet: bool) -> list[str]:
    """The recorder_node command line for ``bag`` (its parameters written to ``folder``)."""
    import yaml

    from .bag import DEFAULT_TOPICS

    values = {"bag": str(bag), "topics": ",".join(DEFAULT_TOPICS), "ready_topics": ",".join(READY_TOPICS)}
    path = Path(folder) / "recorder.yaml"
    path.write_text(yaml.safe_dump({"recorder_node": {"ros__parameters": values}}, sort_keys=False))
    return _node_command("recorder_node", path, quiet)


def set_param(params: dict[str, dict[str, Any]], key: str, value: Any, node: str = SHARED) -> None:
    """Set ``key`` for ``node`` (default: every node, under /**) so that it wins.

    A node-specific entry beats a /** one in ROS 2, so setting a shared value
    also removes the key from every node's own section.  The launcher's flags
    and the launch files' arguments go through here.  An alias (``algo``) sets its parameter (``algorithm``).
    """
    key = ALIASES.get(key, key)
    params.setdefault(node, {})[key] = value
    if node == SHARED:
        for name in NODES:
            params.get(name, {}).pop(key, None)


def apply_overrides(params: dict[str, dict[str, Any]], args: argparse.Namespace) -> set[str]:
    """Put the command-line settings into the parameters (shared ones under /**); the keys ``--set`` gave
    (``NODE.KEY`` or ``KEY``).
    """
    import yaml

    for flag, key in (("world", "world"), ("episodes", "episodes"), ("algo", "algorithm"),
                      ("seed", "seed"), ("robot", "robot"), ("stepping", "stepping")):
        value = getattr(args, flag)
        if value is not None:
            set_param(params, key, value)
    if args.out:
        set_param(params, "run_dir", args.out, "trainer_node")
    if args.use_sim_time is not None:
        set_param(params, "use_sim_time", args.use_sim_time == "true", "agent_node")
    elif "use_sim_time" not in params.get("agent_node", {}) and "use_sim_time" not in params.get(SHARED, {}):
        set_param(params, "use_sim_time", True, "agent_node")
    given = set()
    for item in args.set:
        key, sep, text = item.partition("=")
        if not sep or not key:
            raise ConfigError(f"--set {item!r} is not [NODE.]KEY=VALUE")
        node, dot, name = key.rpartition(".")
        if dot and node not in NODES:
            raise ConfigError(f"--set {item!r}: unknown node {node!r} (nodes: {', '.join(NODES)})")
        try:
            value = yaml.safe_load(text) if text else ""
        except yaml.YAMLError:
            value = text
        set_param(params, name, value, node if dot else SHARED)
        given.add(key)
    return given


def check_run(params: dict[str, dict[str, Any]]) -> dict[str, dict[str, Any]]:
    """Every node's checked parameters, and the world the sim will build; ConfigError on the first problem."""
    from .core.training.factory import build_world

    from .nodes.nav import nav_agent_config
    from .nodes.params import world_family

    checked = check_params(params)
    family = world_family(checked["sim_node"]["world"])
    if family == "arena":
        from .nodes.arena_agent import arena_agent_config

        arena_agent_config(checked["agent_node"])       # a DQN in lock-step, an arena that checks
    elif family == "nav":
        nav_agent_config(checked["agent_node"])         # a DQN in lock-step, or a policy trained on the stage
    else:
        build_world(train_config(checked["sim_node"]))      # the map, robot and endpoints
    _check_eval_policy(checked["agent_node"])
    return checked


def _check_eval_policy(agent: dict[str, Any]) -> None:
    if agent["mode"] == "eval" and not agent["policy"]:
        raise ConfigError("parameter policy of agent_node must name a policy file in mode eval")


def nav_agent_settings(policy: str | None, mode: str | None, stepping: str | None) -> dict[str, Any]:
    """agent_node's settings in a nav world from the launch's ``policy``, ``mode`` and ``stepping`` (None or '':
    not given): a policy is evaluated (mode eval unless ``mode`` says otherwise); ``realtime`` drives a robot,
    with no reset service and mode eval unless ``mode`` says otherwise.
    """
    agent: dict[str, Any] = {}
    if policy:
        agent.update(policy=policy, mode=mode or "eval")
    elif mode is not None:
        agent["mode"] = mode
    if stepping == "realtime":
        agent.update(reset_service="", mode=agent.get("mode", "eval"))
    return agent


def _match_nav_stepping(params: dict[str, dict[str, Any]], args: argparse.Namespace, given: set[str]) -> None:
    """``--stepping realtime`` in a nav world: the agent as nav.launch.py's ``stepping:=realtime`` sets it
    (no reset service, mode eval unless ``--set`` gave the mode: ``given``, :func:`apply_overrides`'s keys).
    """
    from .nodes.params import effective, world_family

    if args.stepping != "realtime" or world_family(effective(params, "sim_node").get("world")) != "nav":
        return
    mode = effective(params, "agent_node").get("mode") if given & {"mode", "agent_node.mode"} else None
    for key, value in nav_agent_settings(None, mode, args.stepping).items():
        set_param(params, key, value, "agent_node")


def match_episode_seeds(params: dict[str, dict[str, Any]]) -> None:
    """A nav world's sim_node seeds its episodes for the agent's mode, unless given: train as ``gridnav train``
    (a lock-step run repeats the headless training), eval as ``gridnav play`` (seed + i).
    """
    from .nodes.nav import is_nav_world
    from .nodes.params import effective

    sim, agent = effective(params, "sim_node"), effective(params, "agent_node")
    if is_nav_world(sim.get("world")) and "episode_seeds" not in sim:
        set_param(params, "episode_seeds", "train" if agent.get("mode", "train") == "train" else "play", "sim_node")


def write_params_file(params: dict[str, dict[str, Any]], folder: Path) -> Path:
    import yaml

    path = Path(folder) / "params.yaml"
    data = {name: {"ros__parameters": values} for name, values in params.items() if values}
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def merged_params_file(config: str | Path, shared: dict[str, Any], per_node: dict[str, dict[str, Any]],
                       folder: str | Path) -> Path:
    """``config`` with ``shared`` (all nodes) and ``per_node`` settings that win, written to ``folder``.

    What the launch files pass to their nodes, so that every launch argument
    reaches its node whatever the file says (see :func:`set_param`).  The nodes' sections are checked
    together first (:func:`check_params`: what no single node can see, such as an agent and a trainer
    on different cells; and an agent in mode eval with no policy), so that ``ros2 launch`` stops with that
    one line before any node starts.
    """
    params = read_params_file(config, nodes=None)      # a robot's file may configure other nodes too
    for key, value in shared.items():
        set_param(params, key, value)
    for node, values in per_node.items():
        for key, value in values.items():
            set_param(params, key, value, node)
    match_episode_seeds(params)
    _check_eval_policy(check_params(params)["agent_node"])
    return write_params_file(params, Path(folder))


# -------------------------------------------------------------- processes

def _node_command(node: str, params_file: Path, quiet: bool) -> list[str]:
    cmd = [sys.executable, "-m", "gridnav_ros.entry", node, "--ros-args", "--params-file", str(params_file)]
    if quiet:
        cmd += ["--log-level", "warn"]
    return cmd


def _stream(pipe, out) -> None:
    for line in iter(pipe.readline, ""):
        out.write(line)
        out.flush()
    pipe.close()


def stop_process(proc: subprocess.Popen, grace: float = STOP_GRACE_S) -> int:
    """SIGINT, then SIGTERM, then SIGKILL; the exit status."""
    for sig, wait in ((signal.SIGINT, grace), (signal.SIGTERM, 2.0), (signal.SIGKILL, 2.0)):
        if proc.poll() is not None:
            break
        try:
            proc.send_signal(sig)
            proc.wait(timeout=wait)
        except subprocess.TimeoutExpired:
            continue
        except ProcessLookupError:
            break
    return proc.wait()


def run_stack(params_file: Path, env: dict[str, str], quiet: bool = False, timeout: float = 0.0,
              out=None, recorder: list[str] | None = None, rviz: list[str] | None = None,
              pass_fds: tuple[int, ...] = ()) -> int:
    """Start the three nodes, stream the trainer's stdout to ``out``; the trainer's status.

    ``recorder`` (a command, :func:`recorder_command`) starts first (the agent waits for it:
    :func:`recording_params`); it and ``rviz`` (a command, its output on stderr) are optional:
    one that exits stops nothing.
    """
    out = out or sys.stdout
    procs: dict[str, subprocess.Popen] = {}

    def start(name: str, cmd: list[str], stdout=None) -> None:
        procs[name] = subprocess.Popen(cmd, env=env, text=True, stdout=stdout, preexec_fn=_die_with_parent,
                                       pass_fds=pass_fds)

    if recorder is not None:
        start("recorder_node", recorder)
    if rviz is not None:
        start("rviz2", rviz, stdout=_stderr_fd())
    for node in NODES:
        start(node, _node_command(node, params_file, quiet), stdout=subprocess.PIPE if node == "trainer_node" else None)
    reader = threading.Thread(target=_stream, args=(procs["trainer_node"].stdout, out), daemon=True)
    reader.start()
    t_end = time.monotonic() + timeout if timeout > 0 else None
    status = None
    gone: set[str] = set()          # the optional processes that exited (the training goes on)
    old_term = signal.signal(signal.SIGTERM, _raise_interrupt)
    try:
        while status is None:
            code = procs["trainer_node"].poll()
            if code is not None:
                status = code
                break
            for node in ("sim_node", "agent_node"):
                code = procs[node].poll()
                if code is not None:
                    if code != EXIT_USAGE:      # a bad parameter: the node said so in one line
                        print(f"gridnav_launch: {node} exited with status {code}; stopping", file=sys.stderr)
                    status = code or 1
            for name in ("recorder_node", "rviz2"):
                if name in procs and name not in gone and procs[name].poll() is not None:
                    gone.add(name)
                    print(f"gridnav_launch: {name} exited with status {procs[name].returncode}; training goes on",
                          file=sys.stderr)
            if t_end is not None and time.monotonic() > t_end and status is None:
                print(f"gridnav_launch: error: no result after {timeout:g} s; stopping", file=sys.stderr)
                status = 1
            if status is None:
                time.sleep(0.05)        # polling the children's exit status
    except KeyboardInterrupt:
        status = 130
    finally:
        for node in ("trainer_node", "agent_node", "sim_node", "recorder_node", "rviz2"):
            if node not in procs:
                continue
            code = stop_process(procs[node], RECORDER_GRACE_S if node == "recorder_node" else STOP_GRACE_S)
            if node == "trainer_node" and status == 130:
                status = code if code else 130
            if node == "recorder_node" and code and not status:
                print(f"gridnav_launch: recorder_node exited with status {code}: the bag may be incomplete",
                      file=sys.stderr)
                status = code
        reader.join(timeout=2.0)
        signal.signal(signal.SIGTERM, old_term)
    return status


def _stderr_fd():
    """Our stderr as a child's stdout (stdout carries only the /episode_stats lines)."""
    try:
        return sys.stderr.fileno()
    except (AttributeError, OSError, ValueError):
        return subprocess.DEVNULL


def _die_with_parent() -> None:
    """In a child, before exec: SIGTERM it when the launcher dies, even by SIGKILL (Linux).

    SIGTERM is a stop request to the nodes: the agent saves its policy, the
    trainer writes its summary, and nothing is left running.
    """
    if sys.platform.startswith("linux"):
        import ctypes

        PR_SET_PDEATHSIG = 1
        ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, int(signal.SIGTERM), 0, 0, 0)


def _raise_interrupt(_signum, _frame):
    raise KeyboardInterrupt


def main(argv: Sequence[str] | None = None) -> int:
    """Console script ``gridnav_launch`` (``python -m gridnav_ros.launcher``)."""
    args = build_parser().parse_args(argv)
    try:
        config = Path(args.config) if args.config else default_config()
        params = read_params_file(config)
        _match_nav_stepping(params, args, apply_overrides(params, args))
        match_episode_seeds(params)
        checked = check_run(params)
        t, a = checked["trainer_node"], checked["agent_node"]
        run_dir = t["run_dir"]
        if not run_dir:
            from .core.records.runlog import default_run_dir

            run_dir = str(default_run_dir(t["out"], t["world"] or "map", t["algorithm"], t["seed"]))
            set_param(params, "run_dir", run_dir, "trainer_node")
        if not a["policy_out"]:     # the agent saves straight into the run folder
            from .core.training.factory import policy_file_name
            from .nodes.params import train_config

            name = policy_file_name(a["algorithm"], train_config(a).pg)
            set_param(params, "policy_out", str(Path(run_dir) / name), "agent_node")
        bag = rviz = None
        if args.record is not None:
            from .bag import check_record_dir

            bag = check_record_dir(args.record)
            for node, values in recording_params(bag).items():
                for key, value in values.items():
                    set_param(params, key, value, node)
        if args.rviz is not None:
            sim_time = params.get("agent_node", {}).get("use_sim_time", params.get(SHARED, {}).get("use_sim_time"))
            rviz = rviz_command(args.rviz, bool(sim_time))
        from .nodes.domain import lease_domain

        lease = lease_domain(args.domain_id, exported=os.environ.get("ROS_DOMAIN_ID", "").strip())
    except ConfigError as exc:
        print(f"gridnav_launch: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    domain = f"ROS_DOMAIN_ID={lease.domain_id}"
    print(f"gridnav_launch: {config} -> run folder {run_dir} ({domain}; listen in from another shell: {domain} "
          "ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST ros2 topic echo /episode_stats)", file=sys.stderr, flush=True)
    env = lease.env()
    root = str(Path(__file__).resolve().parent.parent)
    env["PYTHONPATH"] = root + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
    env.setdefault("PYTHONUNBUFFERED", "1")
    with lease, tempfile.TemporaryDirectory(prefix="gridnav_launch_") as tmp:
        params_file = write_params_file(params, Path(tmp))
        recorder = None
        if bag is not None:
            recorder = recorder_command(bag, Path(tmp), args.quiet)
            print(f"gridnav_launch: recording a bag into {bag}", file=sys.stderr, flush=True)
        status = run_stack(params_file, env, quiet=args.quiet, timeout=args.timeout, recorder=recorder, rviz=rviz,
                           pass_fds=lease.pass_fds)
    print(f"gridnav_launch: finished with status {status}; run folder {run_dir}; {domain}", file=sys.stderr,
          flush=True)
    if bag is not None:
        from .bag import is_bag

        print(f"gridnav_launch: bag {bag}" + ("" if is_bag(bag) else " was not written (see the recorder's log)"),
              file=sys.stderr, flush=True)
    _print_summary(Path(run_dir) / "summary.json")
    return status


def _print_summary(path: Path) -> None:
    """The results table, on stderr (stdout carries only the /episode_stats JSON lines)."""
    import json

    from .cli import format_summary
    from .core.training.arena import format_arena_summary

    try:
        summary = json.loads(path.read_text())
        table = format_arena_summary if "step_cap" in summary else format_summary     # an arena run
        print(table(summary), file=sys.stderr, flush=True)
    except (OSError, ValueError, KeyError):
        pass        # no summary (the run stopped early): the status line said so


if __name__ == "__main__":
    sys.exit(main())
