"""Suite-wide collection rule: the long fuzzing runs (marker `fuzz`) run
only when asked for by name (`pytest -m fuzz`); `make test` runs the short
seeded fuzzers that sit beside them."""

from __future__ import annotations

import pytest


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    if "fuzz" in (config.option.markexpr or ""):
        return
    fuzz = [item for item in items if item.get_closest_marker("fuzz")]
    if fuzz:
        config.hook.pytest_deselected(items=fuzz)
        items[:] = [item for item in items if not item.get_closest_marker("fuzz")]
