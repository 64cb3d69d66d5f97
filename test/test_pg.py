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

"""Known-answer and behaviour tests of the policy-based agents (torch, CPU, no ROS)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

torch = pytest.importorskip("torch")

from gridnav_ros.cli import main  # noqa: E402
from gridnav_ros.core.training.config import make_config  # noqa: E402
from gridnav_ros.core.base.errors import ConfigError  # noqa: E402
from gridnav_ros.core.training.factory import build_agent, build_world  # noqa: E402
from gridnav_ros.core.agents.pg import (ActionSpec, PolicyAgent, TabularActorCritic, gae,  # noqa: E402
                                        make_pg_config, returns_to_go)
from gridnav_ros.core.agents.pg.distributions import (categorical_entropy,  # noqa: E402
                                                      categorical_log_prob, gaussian_entropy,
                                                      gaussian_log_prob, sample_categorical, tanh_log_det)
from gridnav_ros.core.agents.pg.losses import clipped_surrogate, value_loss  # noqa: E402
from gridnav_ros.core.agents.pg.network import ActorCriticNet  # noqa: E402
from gridnav_ros.core.agents.pg.optim import FlatOptimizer  # noqa: E402
from gridnav_ros.core.training.session import run_training  # noqa: E402
from resume_harness import cut_and_resume, records  # noqa: E402

# ------------------------------------------------------------------ returns and advantages


def test_returns_to_go_by_hand():
    # one env, 5 steps: an episode that terminates at t=1, one truncated at t=3, one still running at t=4
    r = [1.0, 2.0, 3.0, 4.0, 5.0]
    term = [False, True, False, False, False]
    trunc = [False, False, False, True, False]
    nv = [9.0, 9.0, 9.0, 10.0, 20.0]          # V(s') of each step; only truncation / rollout end use it
    g = 0.5
    want = [1 + g * 2,            # t0: r0 + γ r1 (t1 terminated)
            2.0,                  # t1
            3 + g * (4 + g * 10),  # t2: r2 + γ (r3 + γ V(s'3)) (t3 truncated: bootstrap)
            4 + g * 10,            # t3
            5 + g * 20]            # t4: the rollout's end bootstraps
    np.testing.assert_allclose(returns_to_go(r, term, trunc, nv, g), want)


def test_gae_by_hand_and_lambda_one_is_returns_minus_values():
    r = np.array([1.0, 0.0, 2.0, 1.0])
    v = np.array([0.5, 1.0, 1.5, 2.0])
    nv = np.array([1.0, 1.5, 7.0, 3.0])       # t2 ended (terminated): its V(s') must not count
    term = np.array([False, False, True, False])
    trunc = np.zeros(4, dtype=bool)
    g, lam = 0.9, 0.8
    d = [r[0] + g * nv[0] - v[0], r[1] + g * nv[1] - v[1], r[2] - v[2], r[3] + g * nv[3] - v[3]]
    a2 = d[2]
    a1 = d[1] + g * lam * a2
    a0 = d[0] + g * lam * a1
    np.testing.assert_allclose(gae(r, v, nv, term, trunc, g, lam), [a0, a1, a2, d[3]])
    # λ = 1: advantages + V = discounted returns (with the same bootstraps)
    np.testing.assert_allclose(gae(r, v, nv, term, trunc, g, 1.0) + v, returns_to_go(r, term, trunc, nv, g))
    # λ = 0: the one-step TD errors
    np.testing.assert_allclose(gae(r, v, nv, term, trunc, g, 0.0), d)


def test_gae_truncation_bootstraps_but_does_not_carry():
    r, v = np.array([1.0, 1.0]), np.array([0.0, 0.0])
    nv = np.array([5.0, 0.0])
    a = gae(r, v, nv, [False, False], [True, False], 0.5, 1.0)
    assert a[0] == pytest.approx(1 + 0.5 * 5.0)       # bootstraps from V(s'0), not from step 1
    assert a[1] == pytest.approx(1.0)


def test_gae_batched_columns_are_independent():
    rng = np.random.default_rng(0)
    T, K = 7, 3
    r, v, nv = rng.normal(size=(T, K)), rng.normal(size=(T, K)), rng.normal(size=(T, K))
    term, trunc = rng.random((T, K)) < 0.2, rng.random((T, K)) < 0.2
    both = gae(r, v, nv, term, trunc, 0.99, 0.95)
    for k in range(K):
        np.testing.assert_allclose(both[:, k], gae(r[:, k], v[:, k], nv[:, k], term[:, k], trunc[:, k], 0.99, 0.95))


# ------------------------------------------------------------------ distributions and losses


def test_softmax_log_prob_and_entropy_closed_form():
    logits = torch.tensor([[1.0, 2.0, 0.5], [0.0, 0.0, 0.0]], dtype=torch.float64)
    a = torch.tensor([1, 2])
    p = np.exp(logits.numpy()) / np.exp(logits.numpy()).sum(1, keepdims=True)
    np.testing.assert_allclose(categorical_log_prob(logits, a).numpy(), np.log([p[0, 1], p[1, 2]]))
    np.testing.assert_allclose(categorical_entropy(logits).numpy(), -(p * np.log(p)).sum(1))
    assert categorical_entropy(logits)[1].item() == pytest.approx(math.log(3))


def test_gaussian_log_prob_entropy_and_tanh_correction():
    mean = torch.tensor([[0.5, -1.0]], dtype=torch.float64)
    log_std = torch.tensor([0.2, -0.3], dtype=torch.float64)
    u = torch.tensor([[1.0, 0.0]], dtype=torch.float64)
    s = np.exp(log_std.numpy())
    want = sum(-0.5 * ((u[0, i].item() - mean[0, i].item()) / s[i]) ** 2 - math.log(s[i]) - 0.5 * math.log(2 * math.pi)
               for i in range(2))
    assert gaussian_log_prob(mean, log_std, u).item() == pytest.approx(want)
    assert gaussian_entropy(log_std, torch.Size([1])).item() == pytest.approx(
        sum(0.5 + 0.5 * math.log(2 * math.pi) + math.log(si) for si in s))
    x = torch.tensor([[0.3, -2.0, 8.0]], dtype=torch.float64)
    assert tanh_log_det(x).item() == pytest.approx(float(np.log(1 - np.tanh(x.numpy()) ** 2).sum()), rel=1e-6)


def test_gumbel_sampling_follows_the_softmax():
    rng = np.random.default_rng(3)
    logits = np.log(np.array([[0.2, 0.5, 0.3]])).repeat(20000, axis=0)
    counts = np.bincount(sample_categorical(logits, rng), minlength=3) / 20000
    np.testing.assert_allclose(counts, [0.2, 0.5, 0.3], atol=0.015)


def test_clipped_surrogate_on_a_hand_built_batch():
    ratio = torch.tensor([0.5, 1.1, 1.5, 0.7])
    adv = torch.tensor([1.0, 1.0, 1.0, -2.0])
    # min(ρA, clip(ρ, 0.8, 1.2)A): 0.5 ; 1.1 ; 1.2 ; min(-1.4, -1.6) = -1.6
    assert clipped_surrogate(ratio.log(), adv, 0.2).item() == pytest.approx(-(0.5 + 1.1 + 1.2 - 1.6) / 4)


def test_value_clipping_is_pessimistic():
    v, ret, old = torch.tensor([2.0]), torch.tensor([3.0]), torch.tensor([0.0])
    assert value_loss(v, ret).item() == pytest.approx(1.0)
    # clipped: 0 + clip(2, -0.5, 0.5) = 0.5 → (3 - 0.5)² = 6.25 > 1
    assert value_loss(v, ret, old, 0.5).item() == pytest.approx(6.25)


def test_flat_optimizer_matches_torch_adam_and_rmsprop():
    for kind, ref in (("adam", lambda p: torch.optim.Adam(p, lr=1e-2, eps=1e-5)),
                      ("rmsprop", lambda p: torch.optim.RMSprop(p, lr=1e-2, alpha=0.99, eps=1e-5))):
        torch.manual_seed(0)
        a = ActorCriticNet(3, 2, continuous=False, hidden=[8, 8])
        b = ActorCriticNet(3, 2, continuous=False, hidden=[8, 8])
        b.load_state_dict(a.state_dict())
        flat, opt = FlatOptimizer(a, kind, lr=1e-2, eps=1e-5), ref(b.parameters())
        x = torch.randn(16, 3)
        for _ in range(5):
            for net in (a, b):
                out, v = net(x)
                (out.pow(2).sum() + v.sum() * 3).backward()
            flat.clip_grad_norm(0.5)
            torch.nn.utils.clip_grad_norm_(b.parameters(), 0.5)
            flat.step()
            opt.step()
            flat.zero_grad()
            opt.zero_grad()
        for (name, pa), pb in zip(a.named_parameters(), b.parameters()):
            torch.testing.assert_close(pa, pb, rtol=1e-5, atol=1e-6, msg=f"{kind} {name}")


def test_numpy_acting_forward_equals_torch():
    for shared in (False, True):
        net = ActorCriticNet(5, 3, continuous=False, hidden=[16, 8], shared=shared)
        FlatOptimizer(net)
        x = torch.randn(4, 5)
        with torch.no_grad():
            want = net.policy(x).numpy()
        np.testing.assert_allclose(net.numpy_policy()(x.numpy()), want, rtol=1e-5, atol=1e-6)


# ------------------------------------------------------------------ options and bad input


@pytest.mark.parametrize("options, fragment", [
    ({"clip_range": 0}, "clip_range=0"),
    ({"clip_range": -0.1}, "clip_range=-0.1"),
    ({"gae_lambda": 1.5}, "gae_lambda"),
    ({"gae_lambda": -0.1}, "gae_lambda"),
    ({"bogus": 1}, "unknown pg option 'bogus'"),
    ({"network": "tabular"}, "network=tabular"),
    ({"lr_schedule": "linear"}, "needs total_steps"),
    ({"preset": "atari"}, "unknown pg preset 'atari'"),
    ({"envs": 10 ** 9}, "envs=1000000000 is more than 1024"),
])
def test_bad_options_name_the_value(options, fragment):
    with pytest.raises(ConfigError, match=fragment.replace("(", r"\(")):
        make_pg_config("ppo", options)


@pytest.mark.parametrize("options, fragment", [
    ({"n_steps": 10 ** 15}, "pg n_steps=1000000000000000 x 1 envs"),
    ({"hidden": [10 ** 7, 10 ** 7]}, r"pg hidden=\[10000000, 10000000\] over 9 inputs"),
])
def test_sizes_beyond_the_machine_are_refused_before_allocating(options, fragment):
    with pytest.raises(ConfigError, match=fragment + ".* GiB, more than the .* GiB of memory this machine has"):
        PolicyAgent(9, ActionSpec(n=4), make_pg_config("ppo", options))


@pytest.mark.parametrize("argv, fragment", [
    (["--world", "grid4", "--algo", "ppo", "--pg", "clip_range=0"], "clip_range=0"),
    (["--world", "grid4", "--algo", "a2c", "--pg", "gae_lambda=2"], "gae_lambda"),
    (["--world", "grid4", "--algo", "ppo", "--pg", "action=gaussian"], "action=gaussian"),
    (["--env", "Pendulum-v1", "--algo", "ppo", "--pg", "action=discrete"], "action=discrete"),
    (["--env", "Pendulum-v1", "--algo", "dqn"], "chooses among discrete actions"),
    (["--env", "CartPole-v1", "--algo", "actor_critic", "--pg", "network=tabular"], "network=tabular"),
])
def test_cli_bad_input_is_one_line_exit_2(tmp_path, capsys, argv, fragment):
    assert main(["train", "--no-progress", "--episodes", "2", "--out", str(tmp_path / "r")] + argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("gridnav: error:") and fragment in err[0], err


# ------------------------------------------------------------------ learning


def _grid_cfg(algo, tmp_path, **pg):
    return make_config({"world": "grid4", "algo": algo, "episodes": 60, "seed": 2, "pg": pg,
                        "run_dir": str(tmp_path / algo), "plot": False})


@pytest.mark.parametrize("algo, pg", [
    ("reinforce", {}),
    ("actor_critic", {}),
    ("a2c", {"n_steps": 8}),
    ("ppo", {"preset": "grid"}),
    ("actor_critic", {"network": "tabular", "lr": 0.5}),
])
def test_seeded_run_solves_grid4(tmp_path, algo, pg):
    summary, agent, _ = run_training(_grid_cfg(algo, tmp_path, **pg))
    assert summary["greedy_steps"] == summary["optimal_steps"] == 6, summary
    assert summary["success_rate"] > 0.5


def test_same_seed_same_curve(tmp_path):
    curves = []
    for name in ("a", "b"):
        cfg = make_config({"world": "grid4", "algo": "ppo", "episodes": 15, "seed": 5, "plot": False,
                           "pg": {"n_steps": 16, "batch_size": 8, "epochs": 2}, "run_dir": str(tmp_path / name)})
        run_training(cfg)
        curves.append([(r["steps"], r["return"]) for r in
                       map(json.loads, (tmp_path / name / "episodes.jsonl").read_text().splitlines())])
    assert curves[0] == curves[1] and len(curves[0]) == 15


def test_tabular_actor_critic_update_by_hand():
    ac = TabularActorCritic(2, 2, lr=0.5, critic_lr=0.25, gamma=0.9, rng=np.random.default_rng(0))
    ac.V[1] = 2.0
    ac.observe(0, 1, 1.0, 1, terminated=False)
    delta = 1.0 + 0.9 * 2.0 - 0.0
    assert ac.V[0] == pytest.approx(0.25 * delta)
    np.testing.assert_allclose(ac.H[0], 0.5 * delta * (np.array([0.0, 1.0]) - 0.5))
    ac.observe(1, 0, 0.0, 0, terminated=True)          # terminal: no bootstrap
    assert ac.V[1] == pytest.approx(2.0 + 0.25 * (0.0 - 2.0))


def test_checkpoint_round_trip_continues_identically(tmp_path):
    cfg = make_config({"world": "grid4", "algo": "ppo", "seed": 3, "pg": {"n_steps": 16, "batch_size": 8}})
    world = build_world(cfg)

    def agent():
        return build_agent(cfg, world.n_states, world.n_actions, world)

    a = agent()
    assert (a.n_states, a.n_actions) == (world.n_states, world.n_actions)     # agent_node compares them
    states = np.arange(world.n_states)

    def step(x, t):
        action = x.act_batch([int(states[t % len(states)])])
        x.observe_batch([-1.0], [int(states[(t + 1) % len(states)])], [False], [False])
        return action.tolist()

    for t in range(21):                      # an update at 16, a partial rollout of 5 held
        step(a, t)
    a.save(tmp_path / "p.pt")
    b = agent()
    b.load(tmp_path / "p.pt")
    assert (b.steps, b.updates, len(b._rollout)) == (a.steps, a.updates, len(a._rollout)) == (21, 1, 5)
    for t in range(21, 40):                  # both go on: the same actions and the same weights
        assert step(a, t) == step(b, t)
    np.testing.assert_array_equal(a.q_values(), b.q_values())
    with pytest.raises(ConfigError, match="not a gridnav policy checkpoint"):
        (tmp_path / "junk.pt").write_bytes(b"not a checkpoint")
        b.load(tmp_path / "junk.pt")


@pytest.mark.parametrize("damage, message", [
    (lambda s: s.pop("network"), "lacks 'network'"),
    (lambda s: s.__setitem__("config", "x"), "config is str, not a mapping"),
    (lambda s: s["network"].__setitem__(next(iter(s["network"])), torch.zeros(3, 3)), "size mismatch for"),
    (lambda s: s.__setitem__("rng", "{}"), "not a generator state"),
    (lambda s: s.__setitem__("rollout", [[1, 2]]), "does not fit this agent"),
    (lambda s: s.__setitem__("steps", "x"), "steps is str, not an integer"),
])
def test_a_structurally_wrong_policy_checkpoint_is_one_line(tmp_path, damage, message):
    cfg = make_config({"world": "grid3", "algo": "ppo", "pg": {"n_steps": 8, "batch_size": 4}})
    world = build_world(cfg)
    agent = build_agent(cfg, world.n_states, world.n_actions, world)
    agent.save(tmp_path / "p.pt")
    state = torch.load(tmp_path / "p.pt", weights_only=True)
    damage(state)
    torch.save(state, tmp_path / "bad.pt")
    with pytest.raises(ConfigError, match=message) as err:
        build_agent(cfg, world.n_states, world.n_actions, world).load(tmp_path / "bad.pt")
    assert str(tmp_path / "bad.pt") in str(err.value) and "\n" not in str(err.value)


@pytest.mark.slow
def test_cartpole_ppo_learns_at_smoke_size(tmp_path):
    pytest.importorskip("gymnasium")
    cfg = make_config({"env": "CartPole-v1", "algo": "ppo", "seed": 1, "episodes": 10_000, "eval_episodes": 8,
                       "pg": {"preset": "cartpole", "total_steps": 40_000}, "run_dir": str(tmp_path / "cp"),
                       "plot": False})
    summary, agent, _ = run_training(cfg, checkpoint_every=50)
    assert agent.steps >= 40_000 and summary["env_steps"] == agent.steps
    assert summary["eval"]["mean_return"] >= 300, summary["eval"]
    assert (tmp_path / "cp" / "policy.pt").is_file() and (tmp_path / "cp" / "checkpoint.pt").is_file()


def test_pendulum_continuous_actions_stay_in_bounds(tmp_path):
    pytest.importorskip("gymnasium")
    from gridnav_ros.core.training.factory import build_run

    for squash in (False, True):
        cfg = make_config({"env": "Pendulum-v1", "algo": "ppo", "seed": 1,
                           "pg": {"envs": 2, "n_steps": 64, "squash": squash, "log_std_init": 1.0}})
        parts = build_run(cfg)
        pool, agent = parts.pool, parts.agent
        assert pool.num_envs == 2 and agent.continuous and agent.actions.low == (-2.0,)
        obs, _ = pool.reset()
        for _ in range(70):
            a = agent.act_batch(obs)
            assert a.shape == (2, 1) and np.all(np.abs(a) <= 2.0)
            obs, r, term, trunc, info = pool.step(a)
            agent.observe_batch(r, info["final_obs"], term, trunc)
        assert agent.updates == 1
        pool.close()


def test_gsde_acts_with_the_features_times_a_matrix_drawn_every_sde_sample_freq_steps():
    """With gSDE (SB3's ``use_sde``) env k's action is ``μ(s) + h(s) W_k``, each ``W_k[j, i] ~ N(0, σ[j, i]²)``, drawn
    at each rollout's start and every ``sde_sample_freq`` steps into it; greedy acting is ``μ`` and draws nothing;
    the update's log-probability is the Gaussian of variance ``Σ_j h_j² σ[j, i]²`` (+ 1e-6).
    """
    cfg = make_pg_config("ppo", {"use_sde": True, "sde_sample_freq": 3, "n_steps": 7, "batch_size": 7,
                                 "hidden": [5], "log_std_init": -0.5, "envs": 2})
    agent = PolicyAgent(4, ActionSpec(low=(-50.0, -50.0), high=(50.0, 50.0)), cfg, seed=3, num_envs=2)
    assert tuple(agent.net.log_std.shape) == (5, 2)
    obs = np.random.default_rng(0).normal(size=(2, 4)).astype(np.float32)
    h, mean = agent.net.numpy_policy(features=True)(obs)
    drawn = []
    for t in range(10):                                 # an update at 7: steps 0, 3, 6, then 0 (7), 3 (10 ...)
        greedy = agent.act_batch(obs, greedy=True)
        if t < 7:      # before the update changed the weights
            np.testing.assert_allclose(greedy, mean, rtol=1e-6)
        before = None if agent._sde_noise is None else agent._sde_noise.copy()
        u = agent.act_batch(obs)
        noise = agent._sde_noise
        assert noise.shape == (2, 5, 2)
        drawn.append(before is None or not np.array_equal(before, noise))
        if t < 7:      # before the update changed the weights
            np.testing.assert_allclose(u, mean + np.einsum("bj,bji->bi", h, noise), rtol=1e-6, atol=1e-9)
        agent.observe_batch([0.0, 0.0], obs, [False, False], [False, False])
    assert drawn == [True, False, False, True, False, False, True, True, False, False]
    assert agent.updates == 1
    x = torch.as_tensor(obs)
    out, _, feats = agent.net.forward_features(x)
    mean_t, log_std = agent.net.gaussian(out, feats)
    var = (feats.detach() ** 2) @ torch.exp(2 * agent.net.log_std.detach()) + 1e-6
    torch.testing.assert_close(log_std, 0.5 * torch.log(var))
    a = torch.zeros(2, 2)
    want = torch.distributions.Normal(mean_t, var.sqrt()).log_prob(a).sum(-1)
    torch.testing.assert_close(agent._log_prob_entropy(out, a, features=feats)[0], want)
    for options, fragment in (({"use_sde": True, "squash": True}, "use_sde does not combine with squash"),
                              ({"use_sde": True, "state_dependent_std": True}, "state_dependent_std"),
                              ({"sde_sample_freq": 0}, "sde_sample_freq=0 must be -1")):
        with pytest.raises(ConfigError, match=fragment):
            make_pg_config("ppo", options)
    with pytest.raises(ConfigError, match="use_sde is for a2c and ppo, not td3"):
        make_pg_config("td3", {"use_sde": True})
    with pytest.raises(ConfigError, match="use_sde is for continuous"):
        PolicyAgent(3, ActionSpec(n=2), make_pg_config("ppo", {"use_sde": True}))


def test_policy_agent_refuses_wrong_action_kind():
    with pytest.raises(ConfigError, match="action=gaussian"):
        PolicyAgent(3, ActionSpec(n=2), make_pg_config("ppo", {"action": "gaussian"}))


@pytest.mark.parametrize("settings", [
    {"world": "windy5", "algo": "ppo", "pg": {"preset": "grid", "n_steps": 24}},    # a rollout spans the cut
    {"world": "windy5", "algo": "reinforce", "pg": {"preset": "grid"}},
    {"world": "windy5", "algo": "actor_critic", "pg": {"network": "tabular", "lr": 0.3}},
    {"world": "grid4", "algo": "ppo", "max_steps": 40, "pg": {"n_steps": 100, "batch_size": 25, "hidden": [16]}},
    {"world": "windy5", "algo": "a2c", "max_steps": 40, "pg": {"envs": 1, "n_steps": 5, "hidden": [16]}},
    {"env": "CartPole-v1", "algo": "reinforce", "max_steps": 40, "pg": {"hidden": [16]}},
    {"env": "Pendulum-v1", "algo": "ppo", "max_steps": 40,            # gSDE: the cut is 2 steps after a draw
     "pg": {"envs": 1, "n_steps": 26, "batch_size": 13, "hidden": [16], "use_sde": True, "sde_sample_freq": 5}},
])
def test_a_resumed_policy_run_is_the_uninterrupted_run(tmp_path, settings):
    """A policy agent's run checkpoint holds its weights, optimizer, counters, the rollout so far, its
    last update's losses and the generators: cut and resumed, every record (its loss too) repeats.
    """
    cfg = dict(settings, episodes=20, seed=4, plot=False)
    run_training(make_config(cfg, {"run_dir": str(tmp_path / "straight")}), checkpoint_every=6)
    summary, _, _ = cut_and_resume(cfg, tmp_path / "cut", at=15, every=6)       # the checkpoint is at 12
    assert records(tmp_path / "cut") == records(tmp_path / "straight")
    assert summary["resumed_from"] == 12 and summary["episodes"] == 20


def test_ppo_in_the_arena_writes_the_arena_run_folder(tmp_path):
    cfg = make_config({"world": "arena", "obs": "scan", "algo": "ppo", "episodes": 12, "num_envs": 4, "seed": 1,
                       "eval_episodes": 4, "pg": {"n_steps": 16, "batch_size": 32}, "run_dir": str(tmp_path / "a"),
                       "plot": False})
    summary, agent, _ = run_training(cfg, checkpoint_every=5)
    recs = [json.loads(x) for x in (tmp_path / "a" / "episodes.jsonl").read_text().splitlines()]
    assert [r["episode"] for r in recs] == list(range(1, 13))
    assert all(r["end"] in ("collision", "truncated") for r in recs) and agent.updates >= 1
    assert all(r["collisions"] == (r["end"] == "collision") != r["success"] for r in recs)
    assert summary["eval"]["episodes"] == 4 and summary["mean_steps"] == np.mean([r["steps"] for r in recs])
    assert (tmp_path / "a" / "policy.pt").is_file() and (tmp_path / "a" / "checkpoint.pt").is_file()
    with pytest.raises(ConfigError, match="pixels need"):
        run_training(make_config({"world": "arena", "obs": "pixels", "algo": "ppo", "episodes": 1}), write=False)
    with pytest.raises(ConfigError, match="workers=2"):
        run_training(make_config({"world": "arena", "algo": "a2c", "episodes": 1, "workers": 2}), write=False)


def test_the_arena_policy_agents_default_to_the_arena_preset():
    from gridnav_ros.core.agents.pg.presets import PRESETS
    from gridnav_ros.core.training.factory import arena_agent

    def agent(pg):
        cfg = make_config({"world": "arena", "obs": "scan", "algo": "ppo", "num_envs": 2, "pg": pg})
        assert cfg.pg_config == arena_agent(cfg, cfg.arena_config).config      # the agent is built from it
        return cfg.pg_config

    for key, value in PRESETS["arena"]["ppo"].items():
        assert agent({}).to_dict()[key] == value, key
    assert agent({"batch_size": 64}).batch_size == 64 and agent({}).hidden == (256, 256)
    assert agent({"preset": "default"}).hidden == (64, 64)


def test_a_continuous_velocity_command_in_the_arena(tmp_path):
    from gridnav_ros.core.arena.config import ACTION_DIRECTIONS, ArenaConfig
    from gridnav_ros.core.arena.vec import VecArena

    # a unit command along an action's direction moves exactly as that action
    a, b = VecArena(ArenaConfig(obs="state"), 3, seed=2), VecArena(ArenaConfig(obs="state"), 3, seed=2)
    a.reset()
    b.reset()
    for action in (3, 4, 1):
        oa = a.step(np.array([action, 0, 7]))
        ob = b.step_velocity(ACTION_DIRECTIONS[[action, 0, 7]])
        for x, y in zip(oa, ob):
            np.testing.assert_array_equal(x, y)
    b.step_velocity(np.array([[3.0, 4.0], [0.0, 0.0], [0.0, 0.0]]))      # longer than 1: scaled to speed
    assert np.hypot(*(b.agent[0] - a.agent[0])) == pytest.approx(a.config.agent_speed * a.config.dt * 3)
    with pytest.raises(ConfigError, match="finite"):
        b.step_velocity(np.array([[np.nan, 0.0], [0.0, 0.0], [0.0, 0.0]]))
    cfg = make_config({"world": "arena", "obs": "state", "algo": "ppo", "episodes": 6, "num_envs": 3, "seed": 1,
                       "eval_episodes": 3, "pg": {"action": "gaussian", "n_steps": 16}, "run_dir": str(tmp_path / "c"),
                       "plot": False})
    summary, agent, _ = run_training(cfg)
    assert agent.continuous and agent.actions.dim == 2 and summary["eval"]["episodes"] == 3


def _openblas_threads():
    """The thread count of the OpenBLAS numpy loaded, and a setter for it (None, None where there is none)."""
    import ctypes

    with open("/proc/self/maps") as fh:
        paths = {line.split(None, 5)[-1].strip() for line in fh if "openblas" in line.lower()}
    for path in paths:
        lib = ctypes.CDLL(path)
        for get, put in (("scipy_openblas_get_num_threads64_", "scipy_openblas_set_num_threads64_"),
                         ("openblas_get_num_threads", "openblas_set_num_threads")):
            if hasattr(lib, get):
                return getattr(lib, get), getattr(lib, put)
    return None, None


def test_the_threads_option_holds_numpys_blas_too():
    # numpy's OpenBLAS at a thread per core made the acting forward pass of seed 004's PPO 25x dearer on a busy machine
    get, put = _openblas_threads()
    if get is None:
        pytest.skip("numpy has no OpenBLAS here")
    put(2)
    if get() != 2:
        pytest.skip("this OpenBLAS runs one thread")
    try:
        PolicyAgent(9, ActionSpec(n=4), make_pg_config("ppo", {"threads": 1}))
        assert get() == 1
    finally:
        put(1)
