"""The one base of every error this project raises on bad input or a failed run.

The command line catches :class:`SwarmError` and prints its message as one line (exit 2);
each subclass also derives from the builtin a caller would expect (``ValueError`` for bad
input), so ``except ValueError`` keeps working.
"""

from __future__ import annotations

import sys
from collections.abc import Callable


class SwarmError(Exception):
    """Base of sb3-swarm's errors; the message says what is wrong, naming the field or file."""


def run_entry(prog: str, action: Callable[[], int | None]) -> int:
    """The one error path of every command: run ``action`` and return its exit status.

    0 (or what ``action`` returns) on success; ``--help`` and usage errors keep argparse's
    status; 130 after Ctrl-C; 2 with ``PROG: error: MESSAGE`` as one line on stderr for bad
    input (any :class:`SwarmError`, ``ValueError``, ``OSError``, ``ImportError``).
    """
    try:
        code = action()
    except SystemExit as done:  # --help, or a usage error already printed in one line
        return done.code if isinstance(done.code, int) else 2
    except KeyboardInterrupt:
        print(f"{prog}: interrupted", file=sys.stderr)
        return 130
    except (SwarmError, ValueError, OSError, ImportError) as error:
        print(f"{prog}: error: {error}", file=sys.stderr)
        return 2
    return 0 if code is None else code
