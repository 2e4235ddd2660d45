"""Progress lines on stderr for steps that can take more than a second.

Plain lines rather than a bar library (tqdm, rich): the slow steps are few and of
unknown length (a SymPy derivation, a render, a check), so there is no bar to fill,
and kinegen keeps one dependency fewer. Quiet unless enabled: the CLI enables it when
stderr is a terminal and ``--quiet`` is not given; library calls stay silent.
"""

import sys
import time

_enabled = False
_start = time.perf_counter()


def enable(on: bool = True) -> None:
    """Turn progress lines on (the CLI does, for a terminal without ``--quiet``)."""
    global _enabled
    _enabled = on


def enabled() -> bool:
    return _enabled


def say(text: str) -> None:
    """Announce a step that is starting, as one whole line on stderr (so that it never
    interleaves with a command's own output): ``kinegen [  3.2 s]: <text> ...``."""
    if _enabled:
        print(f"kinegen [{time.perf_counter() - _start:5.1f} s]: {text} ...", file=sys.stderr)
        sys.stderr.flush()


def done() -> None:
    """The end of a step (nothing to print: the next line or the output says it)."""
