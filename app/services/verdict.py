"""The fit's verdict as the app gives it: the engine's, but never "good" with a flagged rep.

The engine judges the curves it was given (``engine.fit_verdict``); it does not know that a
coach included a rep the signal stage flagged (drift, clipping, ...). A fit that used such
a rep may look good and still be off, so it is not called good. The worker, which stores
every verdict the API and the pages show, and ``legpress fit`` both go through :func:`judge`.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

#: Quality code of an otherwise good fit that used a flagged rep.
FLAGGED_QUALITY = "flagged_reps"


def judge(result: Any, lift_flags: Sequence[Sequence[str]]) -> tuple[str, str]:
    """(quality, message) of an engine ``FitResult`` whose i-th lift carried ``lift_flags[i]``.

    Reps the engine itself left out (``result.excluded``) were not used and do not count.
    """
    left_out = {e.index for e in result.excluded}
    used = [flags for i, flags in enumerate(lift_flags) if i not in left_out]
    return verdict(str(result.quality), str(result.message), used)


def verdict(quality: str, message: str, flags_used: Sequence[Sequence[str]]) -> tuple[str, str]:
    """The engine's (quality, message), changed when any rep used carries a flag."""
    flagged = [flags for flags in flags_used if flags]
    if not flagged:
        return quality, message
    n = len(flagged)
    kinds = ", ".join(sorted({flag for flags in flagged for flag in flags}))
    used = f"used {n} flagged rep{'s' if n != 1 else ''} ({kinds})"
    if quality == "good":
        summary = message.removeprefix("Good fit: ").strip()
        summary = summary[:1].upper() + summary[1:]
        it = "it" if n == 1 else "them"
        return FLAGGED_QUALITY, (
            f"Not called a good fit: it {used}. {summary} "
            f"Exclude the flagged rep{'s' if n != 1 else ''} and fit again unless you trust {it}."
        )
    return quality, f"{message} The fit {used}."
