"""Finds each quadruped's gait parameters by random search in simulation; writes gaits.json.

For each body: ``N_CANDIDATES`` parameter sets (the first the hand-set start below, the
rest drawn uniformly from ``ranges`` with ``numpy.random.default_rng(SEED)``), then
``N_REFINE`` more around the best so far (each parameter moved by a normal draw of
``REFINE_SCALE`` of its range, clipped to it), each run
on ``N_EPISODES`` targets of the search seed ``SEARCH_SEED`` (never an evaluation seed)
once clean and once with DART noise (std ``NOISE`` on every action), scored by

    score = success_clean + NOISY_WEIGHT * success_noisy - 0.1 * mean final distance (m)

The best set is written to ``gaits.json`` with its score. Deterministic: the same
command writes the same file. ``--refine N`` instead runs N more refinements around a
body's cached gait (google_barkour_vb, docs/tasks.md). Run:

    MENAGERIE_ROOT=../shared/menagerie python -m producers.embodiment.tasks.locomotion.search [body ...]
"""

from __future__ import annotations

import argparse
import json
import time
from dataclasses import asdict, replace

import numpy as np

from producers.embodiment.sim import backend_mujoco
from producers.embodiment.sim.rollout import Array, SimState
from producers.embodiment.tasks.locomotion.expert import GAITS_PATH, GaitParams, make_expert
from producers.embodiment.tasks.locomotion.task import (
    QUADRUPEDS,
    LocomotionTask,
    make_task,
    sample_goals,
)

SEED, SEARCH_SEED = 0, 1000
N_CANDIDATES, N_REFINE, REFINE_SCALE, N_EPISODES = 24, 12, 0.1, 16
NOISE, NOISY_WEIGHT = 0.1, 0.25


def ranges(task: LocomotionTask) -> dict[str, tuple[float, float]]:
    """Uniform search ranges; lengths scale with the standing height ``h``. A body whose
    knees are straight at home (anymal_c) must bend them: a straight leg's foot Jacobian
    is singular."""
    h = task.body.standing_height
    knee = np.abs(task.body.home_qpos[task.body.joint_qpos[task.body.legs[:, 2]]]).min()
    bend = (0.2, 0.6) if knee < 0.3 else (-0.15, 0.15)
    return {
        "v_max": (0.6 * h, 2.0 * h),
        "settle": (0.5, 2.0),
        "lift": (0.1 * h, 0.3 * h),
        "k_v": (0.0, 0.15),
        "k_att": (0.0, 0.3),
        "k_yaw": (0.5, 3.0),
        "w_max": (0.4, 1.5),
        "knee_bend": bend,
    }


def start(task: LocomotionTask) -> GaitParams:
    """The hand-set first candidate (tried on unitree_a1)."""
    h = task.body.standing_height
    knee = np.abs(task.body.home_qpos[task.body.joint_qpos[task.body.legs[:, 2]]]).min()
    return GaitParams(v_max=1.1 * h, lift=0.15 * h, k_v=0.05, knee_bend=0.4 if knee < 0.3 else 0.0)


class _Noisy:
    def __init__(self, expert, sigma: float, seed: int) -> None:
        self.expert, self.sigma, self.rng = expert, sigma, np.random.default_rng(seed)

    def __call__(self, obs: Array, state: SimState, xp) -> np.ndarray:
        action = np.asarray(self.expert(obs, state, xp))
        noise = self.sigma * self.rng.standard_normal(action.shape)
        return np.clip(action + noise, -1.0, 1.0)


def score(task: LocomotionTask, params: GaitParams, goals: np.ndarray) -> dict[str, float]:
    """Success clean and noisy, mean final distance and the score of ``params``."""
    expert = make_expert(task, params)
    clean = backend_mujoco.run(task, goals, expert)
    noisy = backend_mujoco.run(task, goals, _Noisy(expert, NOISE, SEARCH_SEED))
    out = {
        "success_clean": float(clean.success.mean()),
        "success_noisy": float(noisy.success.mean()),
        "mean_final_distance": float(clean.final_distance.mean()),
    }
    out["score"] = (
        out["success_clean"]
        + NOISY_WEIGHT * out["success_noisy"]
        - 0.1 * out["mean_final_distance"]
    )
    return out


def _drawn(box: dict[str, tuple[float, float]], rng: np.random.Generator) -> GaitParams:
    """A fresh candidate: every searched parameter uniform in its range."""
    return replace(GaitParams(), **{k: float(rng.uniform(lo, hi)) for k, (lo, hi) in box.items()})


def _refined(
    centre: object, box: dict[str, tuple[float, float]], rng: np.random.Generator
) -> GaitParams:
    """A refinement candidate: each searched parameter of the best so far (`centre`, its
    params as a dict) moved by ``REFINE_SCALE`` of its range times a standard normal,
    clipped to the range."""
    assert isinstance(centre, dict)
    moved = {
        k: float(np.clip(centre[k] + REFINE_SCALE * (hi - lo) * rng.standard_normal(), lo, hi))
        for k, (lo, hi) in box.items()
    }
    return replace(GaitParams(**centre), **moved)


def search(robot: str) -> dict[str, object]:
    """The best of ``N_CANDIDATES`` gaits for ``robot`` and its scores."""
    task = make_task(robot)
    goals = sample_goals(task, np.random.default_rng(SEARCH_SEED), N_EPISODES)
    rng = np.random.default_rng(SEED)
    box = ranges(task)
    best: dict[str, object] = {}
    best_score = -np.inf
    for i in range(N_CANDIDATES + N_REFINE):
        if i == 0:
            params = start(task)
        elif i < N_CANDIDATES:
            params = _drawn(box, rng)
        else:
            params = _refined(best["params"], box, rng)
        result = score(task, params, goals)
        print(f"{robot} {i:2d} {result}", flush=True)
        if result["score"] > best_score:
            best_score = float(result["score"])
            best = {"params": asdict(params), "search": result, "candidate": i}
    return best


def refine(robot: str, n: int) -> dict[str, object]:
    """``n`` more refinement candidates around ``robot``'s cached gait (gaits.json), on the
    same targets and scores, drawn with ``default_rng([SEED, n])``; the cached gait stays
    unless one scores higher. Deterministic given gaits.json and ``n``."""
    task = make_task(robot)
    goals = sample_goals(task, np.random.default_rng(SEARCH_SEED), N_EPISODES)
    rng = np.random.default_rng([SEED, n])
    box = ranges(task)
    cached = json.loads(GAITS_PATH.read_text())["bodies"][robot]
    best: dict[str, object] = {k: cached[k] for k in ("params", "search", "candidate", "wall_s")}
    best_score = float(cached["search"]["score"])
    first = N_CANDIDATES + N_REFINE
    for i in range(first, first + n):
        params = _refined(best["params"], box, rng)
        result = score(task, params, goals)
        print(f"{robot} {i:2d} {result}", flush=True)
        if result["score"] > best_score:
            best_score = float(result["score"])
            best = {"params": asdict(params), "search": result, "candidate": i}
    return best | {"refined": n}


def wide(robot: str, n: int, episodes: int, draw: int) -> dict[str, object]:
    """A wider search for a body whose gait falls short (google_barkour_vb): ``n`` fresh
    candidates drawn with ``default_rng([SEED, draw])`` and ``N_REFINE`` refinements around
    the best, each scored on ``episodes`` targets of the search seed (more than
    ``N_EPISODES``, so that a lucky score on few targets is less likely to win), against
    the cached gait scored on the same targets; the cached gait stays unless one scores
    higher. Deterministic given gaits.json and the three numbers."""
    task = make_task(robot)
    goals = sample_goals(task, np.random.default_rng(SEARCH_SEED), episodes)
    rng = np.random.default_rng([SEED, draw])
    box = ranges(task)
    cached = json.loads(GAITS_PATH.read_text())["bodies"][robot]
    result = score(task, replace(GaitParams(), **cached["params"]), goals)
    print(f"{robot} cached {result}", flush=True)
    best: dict[str, object] = dict(cached) | {"search": cached["search"]}
    best_score = float(result["score"])
    for i in range(n + N_REFINE):
        if i < n:
            params = _drawn(box, rng)
        else:
            params = _refined(best["params"], box, rng)
        result = score(task, params, goals)
        print(f"{robot} wide {i:2d} {result}", flush=True)
        if result["score"] > best_score:
            best_score = float(result["score"])
            best = {"params": asdict(params), "search": result, "candidate": f"wide {i}"}
    return best | {"wide": {"candidates": n, "episodes": episodes, "draw": draw}}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("bodies", nargs="*", default=list(QUADRUPEDS))
    parser.add_argument(
        "--refine", type=int, default=0, help="N more refinements around each cached gait"
    )
    parser.add_argument(
        "--wide",
        type=int,
        default=0,
        help="N fresh candidates (and the refinements) against each cached gait",
    )
    parser.add_argument("--episodes", type=int, default=2 * N_EPISODES, help="with --wide")
    parser.add_argument("--draw", type=int, default=1, help="with --wide: the draw's seed")
    args = parser.parse_args(argv)
    for robot in args.bodies:
        began = time.perf_counter()
        if args.wide:
            found = wide(robot, args.wide, args.episodes, args.draw)
            found["wide_wall_s"] = round(time.perf_counter() - began, 1)
        elif args.refine:
            found = refine(robot, args.refine)
            found["refine_wall_s"] = round(time.perf_counter() - began, 1)
        else:
            found = search(robot) | {"wall_s": round(time.perf_counter() - began, 1)}
        write(robot, found)
    return 0


def write(robot: str, found: dict[str, object]) -> None:
    """Put ``robot``'s gait into ``gaits.json`` (read afresh, so runs on other bodies
    in parallel keep theirs)."""
    raw = json.loads(GAITS_PATH.read_text()) if GAITS_PATH.exists() else {}
    bodies = raw.get("bodies", {}) | {robot: found}
    raw = {
        "about": "per-body trot parameters; regenerate with "
        "python -m producers.embodiment.tasks.locomotion.search",
        "search": {
            "seed": SEED,
            "search_seed": SEARCH_SEED,
            "candidates": N_CANDIDATES,
            "refine": N_REFINE,
            "refine_scale": REFINE_SCALE,
            "episodes": N_EPISODES,
            "noise": NOISE,
        },
        "bodies": {k: bodies[k] for k in sorted(bodies)},
    }
    GAITS_PATH.write_text(json.dumps(raw, indent=2, sort_keys=True) + "\n")


if __name__ == "__main__":
    raise SystemExit(main())
