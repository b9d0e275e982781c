"""The request's database session: one transaction per request, inline or in a thread.

The API (``app.api``) and the pages (``app.web``) take it as :data:`DbSession`;
:func:`run_db` runs a request's database work where it costs least.
"""

from __future__ import annotations

from collections.abc import AsyncIterator, Callable
from typing import Annotated, Any, TypeVar

from fastapi import Depends, Request
from sqlalchemy.orm import Session
from starlette.concurrency import run_in_threadpool

SAFE_METHODS = frozenset({"GET", "HEAD", "OPTIONS"})
T = TypeVar("T")


def reads_inline(request: Request) -> bool:
    """Whether this request's database work may run on the event loop itself.

    A read (safe method) of the embedded SQLite database never waits on a lock (WAL) and
    answers from the page cache in well under a millisecond, so handing it to a worker
    thread costs more than it saves: every row SQLite steps releases and retakes the GIL,
    and under concurrent load those handoffs halved the throughput
    (``benchmarks/api_load.py``). Writes (``BEGIN IMMEDIATE`` may wait for the lock) and
    PostgreSQL (a network round trip) go to a thread.
    """
    return request.app.state.db.is_sqlite and request.method in SAFE_METHODS


async def run_db(request: Request, function: Callable[..., T], *args: Any) -> T:
    """Call ``function(*args)`` (database work) inline or in a worker thread, as fits."""
    if reads_inline(request):
        return function(*args)
    return await run_in_threadpool(function, *args)


async def get_db(request: Request) -> AsyncIterator[Session]:
    """One transaction per request: reads for safe methods, an immediate write otherwise.

    Opening a session does no I/O, so it happens here on the event loop; ending it does,
    so it goes through :func:`run_db`.
    """
    write = request.method not in SAFE_METHODS
    session = request.app.state.db.session(write=write)
    try:
        yield session
        if write:
            await run_in_threadpool(session.commit)
    except BaseException:
        await run_db(request, session.rollback)
        raise
    finally:
        await run_db(request, session.close)


DbSession = Annotated[Session, Depends(get_db, scope="function")]
