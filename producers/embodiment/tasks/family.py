"""A task family: what the policy code needs of a task, so the same arms run on any task.

``policies.transfer`` trains, moves and evaluates the frozen-core policy through a
``TaskFamily``: the task of a body, its goals, its expert, which observation column
holds the joint position each actuator commands (the policy's skip connection), which
actuators the DART perturbation of the demonstrations shakes, and a batch runner on the
MuJoCo backend. ``family("reach")`` is the reach task of every experiment so far;
``family("locomotion")`` the quadrupeds' locomote-to-target task (paper §4.5);
``family("arm")`` the arms' reach with gravity on (``tasks/arm``, docs/tasks.md), whose
observation ends in a body-independent task frame that the policy's trunk reads;
``family("humanoid")`` the humanoids' and bipeds' stand-and-reach (``tasks/humanoid``,
docs/tasks.md), with a task frame of the same form.

Every random draw of the policy code is keyed by a purpose string; ``purpose`` prefixes
it with the family's name for every family but reach, so the reach rows stay exactly
what they were and a locomotion draw never coincides with a reach one.
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Generic

import numpy as np

from producers.embodiment.sim.episodes import run_controller
from producers.embodiment.sim.rollout import Controller, Rollout
from producers.embodiment.tasks.episodes import TaskT

if TYPE_CHECKING:
    from producers.embodiment.tasks.humanoid.task import HumanoidTask
    from producers.embodiment.tasks.locomotion.task import LocomotionTask
    from producers.embodiment.tasks.reach.task import ReachTask

FAMILIES: tuple[str, ...] = ("reach", "locomotion", "arm", "humanoid")
INTERFACE = 16
"""The arm task's policy interface (docs/policy.md, "The task-frame core"): a 16-number
body code from the encoder into the trunk and 16 trunk outputs into the head, so the
parts a transfer re-learns from a few target demonstrations are thin."""


def _no_frame(task: Any) -> tuple[int, int] | None:
    return None


@dataclass(frozen=True, eq=False)
class TaskFamily(Generic[TaskT]):
    """One task's family over its task type ``TaskT`` (a `tasks.episodes.BodyTask`)."""

    name: str
    version: str  # the task definition's version, recorded in each experiment's protocol
    make_task: Callable[[str], TaskT]  # robot name -> the body's task
    sample_goals: Callable[[TaskT, np.random.Generator, int], np.ndarray]  # (n, 3)
    plan: Callable[[TaskT, np.ndarray], Controller]  # the expert for a batch of goals
    skip_pairs: Callable[[TaskT], Sequence[tuple[int, int]]]  # (obs column, actuator)
    noise_actuators: Callable[[TaskT], np.ndarray]  # actuator indices the DART noise shakes
    evaluation_goals: Callable[[str, int, int], np.ndarray]  # (robot, n, seed) -> (n, 3)
    reference_body: str = "ur5e"  # a body the task is defined for (the trunk's input width)
    # (start, stop) observation columns of a body-independent task frame, or None
    task_frame: Callable[[Any], tuple[int, int] | None] = _no_frame
    interface: int = 0  # the policy's body/core interface width (0: the budget's hidden)
    # The task's own DART noise (std, normalised action units) for its demonstrations,
    # replacing the budget's ``demo_noise``; None: the budget's (every task but locomotion)
    demo_noise: float | None = None

    def run(self, task: TaskT, goals: np.ndarray, controller: Controller) -> Rollout:
        """One batch of episodes on the MuJoCo backend."""
        return run_controller(task, goals, controller)

    def purpose(self, purpose: str) -> str:
        """The seed purpose ``purpose`` of this family (reach's unprefixed, see above)."""
        return purpose if self.name == "reach" else f"{self.name}/{purpose}"


def _reach() -> TaskFamily[ReachTask]:
    from producers.embodiment.tasks.reach import episodes, expert
    from producers.embodiment.tasks.reach import task as reach

    def skip_pairs(task: ReachTask) -> list[tuple[int, int]]:
        # Each effector-chain actuator skips from its joint's normalised position.
        b = task.body
        return [(int(b.actuator_joint[c]), int(b.joint_actuators[c])) for c in b.chain]

    def noise_actuators(task: ReachTask) -> np.ndarray:
        return np.asarray(task.body.joint_actuators[task.body.chain])

    return TaskFamily(
        name="reach",
        version=reach.TASK_VERSION,
        make_task=reach.make_task,
        sample_goals=reach.sample_goals,
        plan=expert.plan,
        skip_pairs=skip_pairs,
        noise_actuators=noise_actuators,
        evaluation_goals=episodes.evaluation_goals,
    )


def _locomotion() -> TaskFamily[LocomotionTask]:
    from producers.embodiment.tasks.locomotion import episodes, expert
    from producers.embodiment.tasks.locomotion import task as loco

    return TaskFamily(
        name="locomotion",
        version=loco.TASK_VERSION,
        make_task=loco.make_task,
        sample_goals=loco.sample_goals,
        plan=expert.plan,
        skip_pairs=loco.skip_pairs,
        noise_actuators=lambda task: np.arange(task.action_dim),
        evaluation_goals=episodes.evaluation_goals,
        reference_body="go2",
        demo_noise=loco.DEMO_NOISE,
    )


def _arm() -> TaskFamily:
    from producers.embodiment.tasks.arm import episodes, expert
    from producers.embodiment.tasks.arm import task as arm
    from producers.embodiment.tasks.reach.task import sample_goals

    reach = _reach()
    return TaskFamily(
        name="arm",
        version=arm.TASK_VERSION,
        make_task=arm.make_task,
        sample_goals=sample_goals,
        plan=expert.plan,
        skip_pairs=reach.skip_pairs,
        noise_actuators=reach.noise_actuators,
        evaluation_goals=episodes.evaluation_goals,
        task_frame=lambda task: task.task_frame,
        interface=INTERFACE,
    )


def _humanoid() -> TaskFamily[HumanoidTask]:
    from producers.embodiment.tasks.humanoid import episodes, expert
    from producers.embodiment.tasks.humanoid import task as humanoid

    return TaskFamily(
        name="humanoid",
        version=humanoid.TASK_VERSION,
        make_task=humanoid.make_task,
        sample_goals=humanoid.sample_goals,
        plan=expert.plan,
        skip_pairs=humanoid.skip_pairs,
        # Every actuator: the legs' balance is part of what a clone must learn to recover.
        noise_actuators=lambda task: np.arange(task.action_dim),
        evaluation_goals=episodes.evaluation_goals,
        reference_body="g1",
        task_frame=lambda task: task.task_frame,
        interface=INTERFACE,
    )


@functools.cache
def family(name: str) -> TaskFamily[Any]:
    """The task family ``name`` (one of ``FAMILIES``), built once per process.

    Each family is checked against its own task type where it is built (``_reach``,
    ``_locomotion``); a caller that picks one by name holds the tasks it makes as Any.
    """
    if name == "reach":
        return _reach()
    if name == "locomotion":
        return _locomotion()
    if name == "arm":
        return _arm()
    if name == "humanoid":
        return _humanoid()
    raise ValueError(f"task: {name!r} is not one of {FAMILIES}")
