"""The names of the files and folders that training, the sweep and the report share.

The experiment layer (sweep, report) reads run folders through these names and never imports
the training layer (rl_zoo3, Optuna).
"""

from __future__ import annotations

import os
import shlex
import sys
from pathlib import Path

#: A sweep run's record, written last (``RUNS/<algo>/<scale>/seed<k>/done.json``).
DONE = "done.json"
#: Written when a run's training reached its budget, before its evaluation.
TRAINED = "trained.json"
#: A run stopped by its wall-clock cap or a failure: why, and where it stands.
UNFINISHED = "unfinished.json"
#: The heuristics' evaluations of a sweep (``RUNS/heuristics/<scale>/``).
HEURISTICS_DIR = "heuristics"
#: The validation curve the eval callback writes into a training run folder.
EVALUATIONS_FILE = "evaluations.npz"
#: A training run's model after imitation, where evolution strategies follow it.
IMITATION_MODEL = "imitation_model.zip"


def portable_command(command: list[str] | str, root: Path | None = None) -> str:
    """``command`` as a shell line without this machine's paths: the interpreter as ``python``,
    paths under ``root`` (default: the working directory) relative to it."""
    words = shlex.split(command) if isinstance(command, str) else list(command)
    root = Path(root or os.getcwd()).resolve()

    def relative(word: str) -> str:
        if word == sys.executable or Path(word).name.startswith("python") and os.path.isabs(word):
            return "python"
        if os.path.isabs(word) and Path(word).is_relative_to(root):
            return str(Path(word).relative_to(root))
        return word

    return shlex.join(relative(word) for word in words)
