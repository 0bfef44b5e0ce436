"""The README's Python quick start runs as printed."""

from __future__ import annotations

import pathlib

import pytest

README = pathlib.Path(__file__).parent.parent / "README.md"


def quick_start() -> str:
    text = README.read_text()
    start = text.index("### Quick start\n```python\n") + len("### Quick start\n```python\n")
    return text[start : text.index("```", start)]


def test_quick_start_runs(tmp_path: pathlib.Path, monkeypatch: pytest.MonkeyPatch) -> None:
    pytest.importorskip("matplotlib")
    monkeypatch.chdir(tmp_path)
    exec(compile(quick_start(), "README.md", "exec"), {})
    assert (tmp_path / "motion.png").stat().st_size > 10_000
