"""The checked-in configuration reference is the one the keys' declarations generate."""

from __future__ import annotations

import dataclasses
import typing
from pathlib import Path

from zmpwalk.commands.config import (
    REFERENCE_PATH,
    REGENERATE,
    key_unit,
    range_text,
    reference_markdown,
    type_text,
)
from zmpwalk.config import Config
from zmpwalk.settings import param, section

ROOT = Path(__file__).resolve().parents[1]


def test_checked_in_reference_matches_the_code():
    path = ROOT / REFERENCE_PATH
    generated = reference_markdown()
    checked_in = path.read_text(encoding="utf-8") if path.exists() else ""
    assert checked_in == generated, (
        f"{REFERENCE_PATH} differs from what the configuration declares; regenerate it: "
        f"{REGENERATE}"
    )


def test_reference_lists_every_key_of_every_section_with_its_default():
    text = reference_markdown()
    hints = typing.get_type_hints(Config)
    count = 0
    for sec in dataclasses.fields(Config):
        assert f"\n## {sec.name}\n" in text
        body = text.split(f"\n## {sec.name}\n", 1)[1].split("\n## ", 1)[0]
        defaults = getattr(Config(), sec.name)
        for f in dataclasses.fields(hints[sec.name]):
            count += 1
            row = [line for line in body.splitlines() if line.startswith(f"| `{f.name}` |")]
            assert len(row) == 1, f"{sec.name}.{f.name}: {len(row)} rows"
            value = getattr(defaults, f.name)
            if isinstance(value, float):
                assert f"`{value!r}`" in row[0]
    assert f"{count} keys in {len(dataclasses.fields(Config))} sections" in text


@section
class _Toy:
    """A toy section.

    Not shown: only the first paragraph is."""

    period_s: float = param(0.01, gt=0.0, le=0.1, doc="period [s]; between [0-1] of [toy]")
    share: float = param(0.5, ge=0.0, lt=1.0, doc="a share [0-1] of the [toy] load")
    mode: str = param("a", choices=("a", "b"), doc="which | mode")
    gains: tuple[float, float] = param((1.0, 2.0), ge=0.0, doc="gains [N m/rad]")
    limit: float | None = param(None, gt=0.0, doc="optional limit [m/s^2]")
    on: bool = param(True, doc="switch")


@dataclasses.dataclass(frozen=True)
class _ToyRoot:
    toy: _Toy = dataclasses.field(default_factory=_Toy)


def test_units_ranges_and_types_come_from_the_declaration():
    assert key_unit("period [s]; between [0-1]") == "s"
    assert key_unit("a share [0-1] of the [toy] load", frozenset({"toy"})) == "-"
    assert key_unit("no unit here") == "-"
    hints = typing.get_type_hints(_Toy)
    meta = {f.name: f.metadata for f in dataclasses.fields(_Toy)}
    assert range_text(meta["period_s"], hints["period_s"]) == "> 0.0 and <= 0.1"
    assert range_text(meta["share"], hints["share"]) == ">= 0.0 and < 1.0"
    assert range_text(meta["mode"], hints["mode"]) == 'one of `"a"`, `"b"`'
    assert range_text(meta["gains"], hints["gains"]) == "each >= 0.0"
    assert range_text(meta["limit"], hints["limit"]).endswith("or left out (unset)")
    assert type_text(hints["gains"]) == "list of 2 float"
    assert type_text(hints["limit"]) == "float (optional)"
    text = reference_markdown(_ToyRoot)
    assert "6 keys in 1 sections" in text
    assert "A toy section." in text and "Not shown" not in text
    assert "| `period_s` | float | `0.01` | s | > 0.0 and <= 0.1 |" in text
    assert "| `gains` | list of 2 float | `[1.0, 2.0]` | N m/rad | each >= 0.0 |" in text
    assert "| `limit` | float (optional) | `unset` | m/s^2 |" in text
    assert "which \\| mode" in text  # a | in a doc does not break the table
    assert "| `on` | bool | `true` | - | `true` or `false` | switch |" in text
