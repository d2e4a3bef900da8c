"""Work that evaluates claims, off the threads that serve reads: the app's evaluation pool
and the few threads that wait on it.

``POST /claims``, ``POST /claims/{name}/evaluate`` and the bootstrap histogram
(``GET /claims/{name}/bootstrap.svg``) each take a place in the pool first (503 with
Retry-After when there is none), then run in one of the pool's own few threads
(`SPARE_THREADS` more than its workers), waiting for one without holding a thread or a
database connection: a queue of heavy claims cannot hold up ``/healthz`` or a GET.
"""

from __future__ import annotations

import asyncio
import weakref
from collections.abc import Callable
from typing import TypeVar

import anyio.to_thread
from anyio import CapacityLimiter
from fastapi import HTTPException, Request

from ..settings import Settings
from ..verdicts.pool import Busy, EvaluationPool, pool_for

T = TypeVar("T")

#: one limiter per event loop (a limiter belongs to the loop it was made on)
_LIMITERS: weakref.WeakKeyDictionary[asyncio.AbstractEventLoop, dict[int, CapacityLimiter]] = (
    weakref.WeakKeyDictionary()
)


def settings_pool(settings: Settings) -> EvaluationPool:
    """The evaluation pool of an app with `settings` (its ``GATE_CLAIM_*`` bounds)."""
    return pool_for(settings.claim_workers, settings.claim_queue, settings.claim_time_limit_s)


def pool_of(request: Request) -> EvaluationPool:
    """The evaluation pool of the app that serves `request` (its ``GATE_CLAIM_*`` bounds)."""
    return settings_pool(request.app.state.settings)


#: Claim threads beyond the pool's workers: those reading a snapshot or storing a verdict
#: while every worker evaluates. The rest of the admitted claims wait for a thread without
#: holding one (and without a database connection), so a burst of claims never takes the
#: connections and the CPU that /healthz and reads need.
SPARE_THREADS = 2


def loop_limiter(key: int, threads: int) -> CapacityLimiter:
    """The running loop's limiter of `threads` threads named `key` (made on first use)."""
    per_loop = _LIMITERS.setdefault(asyncio.get_running_loop(), {})
    if key not in per_loop:
        per_loop[key] = CapacityLimiter(threads)
    return per_loop[key]


async def in_pool(request: Request, call: Callable[[EvaluationPool], T]) -> T:
    """``call(pool)`` in one of the pool's threads, once admitted to the pool (503 with
    Retry-After when every worker and waiting place is taken)."""
    pool = pool_of(request)
    try:
        with pool.admitted():
            limiter = loop_limiter(id(pool), pool.workers + SPARE_THREADS)
            return await anyio.to_thread.run_sync(call, pool, limiter=limiter)
    except Busy as exc:
        raise HTTPException(503, exc.detail, headers={"Retry-After": str(exc.retry_after)}) from exc
