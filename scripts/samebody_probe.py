"""Decide the transfer path on the positive control only (docs/policy.md, issue 22).

Runs a class's same-body control items (``--control``: ``samebody_arm``, the nine
ordered pairs of ur5e, ur10e, panda, X -> X included; ``samebody_quadruped`` or
``samebody_humanoid``, ``experiments.samebody_class``) at the given seeds and budget,
here, in order, and prints each row and per seed the same-body bonus (mean same-body
gain minus mean cross-body gain). Decision runs use seeds outside the committed
controls' 0-9, so the frozen choice is not fitted to the rows the gate then checks.

    python scripts/samebody_probe.py --seeds 100 101 102 --budget '{"n_adapt": 5}'
    python scripts/samebody_probe.py --control samebody_humanoid --frame-width 16

``--budget '{"restarts": K}'`` prints each restart's successes and per seed each
restart's bonus beside their mean (docs/policy.md, "Restarts").

``--encoder-width E`` narrows the encoder's code alone to ``E`` by patching the module (the
budget's ``encoder_width`` does the same in the producer's own code; a probe of the
quadruped class, docs/policy.md). ``--encoder-norm`` layer-normalises the encoder's code
in every arm.

    python scripts/samebody_probe.py --control samebody_quadruped_v2 --seeds 106 \\
        --budget '{"task_frame": 14, "encoder_width": 64}'

``--no-frame`` runs the variant whose trunk does not read the task frame (the old
architecture on the new task), for comparison only. ``--frame-width W`` makes the last
``W`` observation columns the task frame the trunk reads, and ``--interface K`` sets
the body/core interface width: the variants a transfer path is chosen among.
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np


def _normalise_the_encoder_code() -> None:
    """Replace ``frozen_core.apply`` (read at trace time by every jitted function) with
    the same network whose encoder code is layer-normalised before the silu."""
    import jax
    import jax.numpy as jnp

    from producers.embodiment.policies import frozen_core as pol

    def apply(params: pol.Params, body: dict[str, jax.Array], obs: jax.Array) -> jax.Array:
        x = (obs - body["shift"]) * body["scale"]
        pre = x @ params["encoder"]["w"] + params["encoder"]["b"]
        mean = jnp.mean(pre, axis=-1, keepdims=True)
        std = jnp.sqrt(jnp.var(pre, axis=-1, keepdims=True) + 1e-5)
        h = jax.nn.silu((pre - mean) / std)
        emb = params["embedding"]
        parts = [h, jnp.broadcast_to(emb, (h.shape[0], emb.shape[-1]))]
        width = body["frame"].shape[-1]
        if width:
            parts.append(obs @ body["frame"])
        if pol.is_conditioned(params, width):
            parts.append(jnp.broadcast_to(body["features"], (h.shape[0], pol.N_FEATURES)))
        z = jnp.concatenate(parts, axis=-1)
        for layer in params["trunk"]:
            z = jax.nn.silu(z @ layer["w"] + layer["b"])
        return obs @ body["skip"] + jnp.tanh(z @ params["head"]["w"] + params["head"]["b"])

    pol.apply = apply  # type: ignore[assignment]


def _narrow_the_encoder(width: int) -> None:
    """Replace ``frozen_core.init_body`` and ``init_core`` (looked up at call time) so the
    encoder's code is ``width`` wide while the trunk's output and the head's input keep
    the config's body width."""
    import jax

    from producers.embodiment.policies import frozen_core as pol

    def init_body(key: jax.Array, config: pol.PolicyConfig) -> pol.Params:
        k_enc, k_head = jax.random.split(key)
        return {
            "encoder": pol._dense(k_enc, pol.OBS_PAD, width),
            "head": pol._dense(k_head, config.body_width, pol.ACT_PAD, scale=0.1),
        }

    def init_core(key: jax.Array, config: pol.PolicyConfig) -> pol.Params:
        k_emb, *k_layers = jax.random.split(key, config.trunk_depth + 1)
        first = width + config.embedding_dim + config.task_frame
        first += pol.N_FEATURES if config.conditioned else 0
        sizes = [first] + [config.hidden] * (config.trunk_depth - 1) + [config.body_width]
        pairs = zip(k_layers, sizes[:-1], sizes[1:], strict=True)
        trunk = [pol._dense(k, a, b) for k, a, b in pairs]
        embedding = jax.random.normal(k_emb, (config.embedding_dim,))
        return {"embedding": embedding, "trunk": trunk}

    pol.init_body = init_body
    pol.init_core = init_core


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seeds", type=int, nargs="+", default=[100, 101, 102])
    parser.add_argument("--budget", default="{}", help="Budget fields over full, as JSON")
    parser.add_argument("--no-frame", action="store_true")
    parser.add_argument(
        "--control",
        default="samebody_arm",
        choices=[
            "samebody_arm",
            "samebody_quadruped",
            "samebody_quadruped_v2",
            "samebody_humanoid",
        ],
    )
    parser.add_argument("--frame-width", type=int, default=None)
    parser.add_argument("--interface", type=int, default=None)
    parser.add_argument(
        "--source-noise",
        type=float,
        default=None,
        help="DART noise of the source's demonstrations only (default: the task's)",
    )
    parser.add_argument(
        "--encoder-norm",
        action="store_true",
        help="standardise the encoder's code per sample (a parameter-free layer norm on "
        "its pre-activation) in every arm",
    )
    parser.add_argument(
        "--encoder-width",
        type=int,
        default=None,
        help="the encoder's code width alone; the trunk's output and the head's input "
        "keep the interface width",
    )
    args = parser.parse_args()

    from producers.embodiment.experiments import pairwise, samebody_arm
    from producers.embodiment.experiments.samebody_class import CONTROLS
    from producers.embodiment.policies import transfer
    from producers.embodiment.tasks import family as families

    if args.control == "samebody_arm":
        task, bodies = "arm", samebody_arm.BODIES
    else:
        control = CONTROLS[args.control]
        task, bodies = control.task, control.bodies
    fam = families.family(task)
    if args.no_frame:
        object.__setattr__(fam, "task_frame", lambda env: None)
        transfer.frame_width = lambda task: 0
    if args.frame_width is not None:
        width = args.frame_width

        def frame(env: object) -> tuple[int, int] | None:
            dim = int(env.obs_dim)  # type: ignore[attr-defined]
            return (dim - width, dim) if width else None

        object.__setattr__(fam, "task_frame", frame)
    if args.interface is not None:
        object.__setattr__(fam, "interface", args.interface)
    if args.source_noise is not None:
        demos, sigma = transfer.demonstrations, args.source_noise

        def noised(robot: str, seed: int, n: int, role: str, noise: float, task: str = "reach"):
            if role != "source":
                return demos(robot, seed, n, role, noise, task)
            own = fam.demo_noise
            object.__setattr__(fam, "demo_noise", None)
            try:
                return demos(robot, seed, n, role, sigma, task)
            finally:
                object.__setattr__(fam, "demo_noise", own)

        transfer.demonstrations = noised  # type: ignore[assignment]
    if args.encoder_norm:
        _normalise_the_encoder_code()
    if args.encoder_width is not None:
        _narrow_the_encoder(args.encoder_width)
    budget = transfer.Budget.from_dict({"n_adapt": 5, **json.loads(args.budget)})
    variant = {
        "frame_width": transfer.frame_width(task, budget.task_frame),
        "interface": budget.interface or fam.interface,
        "source_noise": args.source_noise,
        "encoder_norm": args.encoder_norm,
        "encoder_width": args.encoder_width or budget.encoder_width,
    }
    print(json.dumps({"budget": budget.to_dict(), "task": task, **variant}), flush=True)
    bonus = []
    for seed in args.seeds:
        # gains per restart, same-body and cross-body: shape (pairs, restarts)
        same: list[list[float]] = []
        cross: list[list[float]] = []
        for unit, s, _ in samebody_arm.items(bodies, [seed], {}):
            t = time.perf_counter()
            trans, scratch = pairwise.restart_successes(
                unit["source"], unit["target"], s, budget, task
            )
            gains = [a - b for a, b in zip(trans, scratch, strict=True)]
            (same if unit["source"] == unit["target"] else cross).append(gains)
            row: dict[str, object] = {
                "success_transfer": float(np.mean(trans)),
                "success_scratch": float(np.mean(scratch)),
                "transfer_gain": float(np.mean(gains)),
            }
            if budget.restarts > 1:
                row |= {"transfer_by_restart": trans, "scratch_by_restart": scratch}
            out = {**unit, "seed": s, **row, "s": round(time.perf_counter() - t, 1)}
            print(json.dumps(out), flush=True)
        by_restart = np.mean(same, axis=0) - np.mean(cross, axis=0)
        bonus.append(float(np.mean(by_restart)))
        summary = {"seed": seed, "same": np.mean(same), "cross": np.mean(cross)}
        print(
            json.dumps({**summary, "bonus": bonus[-1], "bonus_by_restart": by_restart.tolist()}),
            flush=True,
        )
    print(json.dumps({"mean_bonus": float(np.mean(bonus)), "bonus": bonus}), flush=True)


if __name__ == "__main__":
    main()
