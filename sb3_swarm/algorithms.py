"""Registry of this project's algorithms, by the name their zips carry."""

from __future__ import annotations

PROJECT_ALGORITHMS: dict[str, type] = {}
