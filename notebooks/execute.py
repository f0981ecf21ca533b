"""Execute the notebooks in place, storing their outputs, with the tiny CI budgets.

    python notebooks/execute.py                      # every notebook in notebooks/
    python notebooks/execute.py notebooks/01_quickstart.ipynb

Each notebook runs top to bottom in a fresh kernel with ``SB3_SWARM_CI=1`` (as ``.ci/run``
runs them), so that a reader browsing the repository sees its tables and figures. Needs the
``notebooks`` extra (``pip install -c constraints.txt -e ".[notebooks]"``).
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from collections.abc import Sequence
from pathlib import Path

HERE = Path(__file__).resolve().parent


def execute(path: Path, timeout: int = 900) -> float:
    """Run ``path`` in a fresh kernel and write it back with its outputs; return the seconds."""
    import nbformat
    from nbclient import NotebookClient

    notebook = nbformat.read(path, as_version=4)
    start = time.perf_counter()
    NotebookClient(notebook, timeout=timeout, kernel_name="python3",
                   resources={"metadata": {"path": str(path.parent)}}).execute()
    nbformat.write(notebook, path)
    return time.perf_counter() - start


def main(argv: Sequence[str] | None = None) -> int:
    """Execute the given notebooks (default: all of them); 1 if one failed."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("notebooks", nargs="*", type=Path, help="default: notebooks/*.ipynb")
    args = parser.parse_args(argv)
    os.environ["SB3_SWARM_CI"] = "1"  # the kernels inherit it
    failed = []
    for path in args.notebooks or sorted(HERE.glob("*.ipynb")):
        try:
            print(f"{path.name}: {execute(path):.0f} s", flush=True)
        except Exception as error:  # a failing cell: report it, go on with the others
            print(f"{path.name}: failed: {str(error).strip().splitlines()[-1]}", file=sys.stderr)
            failed.append(path.name)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
