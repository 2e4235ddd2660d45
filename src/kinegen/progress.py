"""Progress lines on stderr for steps that can take more than a second.

Plain lines rather than a bar library (tqdm, rich): the slow steps are few and of
unknown length (a SymPy derivation, a render, a check), so there is no bar to fill,
and kinegen keeps one dependency fewer. Quiet unless enabled: the CLI enables it when
stderr is a terminal and ``--quiet`` is not given; library calls stay silent.
"""

import sys
import time

_enabled = False
_last = None  # (text, start) of the step announced last


def enable(on: bool = True) -> None:
    """Turn progress lines on (the CLI does, for a terminal without ``--quiet``)."""
    global _enabled
    _enabled = on


def enabled() -> bool:
    return _enabled


def say(text: str) -> None:
    """Announce a step that is starting: ``kinegen: <text> ...`` (and how long the
    previous one took) on stderr, when enabled."""
    global _last
    if not _enabled:
        return
    now = time.perf_counter()
    if _last is not None:
        print(f"  ({now - _last[1]:.1f} s)", file=sys.stderr, flush=True)
    print(f"kinegen: {text} ...", end="", file=sys.stderr, flush=True)
    _last = (text, now)


def done() -> None:
    """End the current step's line (its duration), when enabled."""
    global _last
    if _enabled and _last is not None:
        print(f"  ({time.perf_counter() - _last[1]:.1f} s)", file=sys.stderr, flush=True)
    _last = None
