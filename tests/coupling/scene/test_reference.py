"""docs/scene-reference.md is generated from the schema (coupling.scene.reference) and current."""
from pathlib import Path

import pytest

from coupling.scene import reference as R
from coupling.scene.schema import SCHEMA, Key, all_keys, number, quantity
from coupling.scene import units as U

ROOT = Path(__file__).resolve().parents[3]


def test_committed_reference_is_current():
    committed = (ROOT / "docs" / "scene-reference.md").read_text(encoding="utf-8")
    assert committed == R.render(), (
        "docs/scene-reference.md is stale: run "
        "`.venv/bin/python -m coupling.scene.reference > docs/scene-reference.md`")


def test_every_schema_key_has_a_meaning_and_nothing_else_does():
    keys = set(all_keys())
    assert keys - set(R.MEANING) == set()
    assert set(R.MEANING) - keys == set()


def test_every_key_is_a_row_with_its_required_flag():
    text = R.render()
    for path, node in R.rows():
        if node is None:
            assert f"## `[{path}]`" in text
        else:
            row = next(line for line in text.splitlines() if line.startswith(f"| `{path}` |"))
            assert ("**required**" in row) == node.required


def test_ranges_and_units_are_read_from_the_readers():
    assert R.describe(number(0.0, 1.0, lo_open=True)) == ("number", "-", "(0, 1]")
    kind, si, rng = R.describe(quantity(U.LENGTH, nonnegative=True))
    assert (si, rng) == ("m", ">= 0") and kind.startswith("a length")
    row = next(line for line in R.render().splitlines() if line.startswith("| `process.gas.cutoff` |"))
    assert '"0.5 mm"' in row and "| m | >= 0 |" in row


def test_a_reader_it_cannot_describe_is_an_error():
    with pytest.raises(ValueError, match="no description"):
        R.describe(lambda v: v)


def test_a_key_without_a_meaning_is_an_error(monkeypatch):
    monkeypatch.setitem(SCHEMA["drum"], "colour", Key(lambda v: v))
    monkeypatch.setattr(R, "describe", lambda read: ("x", "-", ""))
    with pytest.raises(KeyError, match="drum.colour"):
        R.render()
