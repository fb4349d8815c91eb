"""The checked-in command-line reference is the one the parsers generate."""

from __future__ import annotations

from pathlib import Path

from zmpwalk.cli import COMMANDS
from zmpwalk.cli_reference import REFERENCE_PATH, REGENERATE, reference_markdown

ROOT = Path(__file__).resolve().parents[1]


def test_checked_in_cli_reference_matches_the_parsers():
    path = ROOT / REFERENCE_PATH
    generated = reference_markdown()
    checked_in = path.read_text(encoding="utf-8") if path.exists() else ""
    assert checked_in == generated, (
        f"{REFERENCE_PATH} differs from what the parsers declare; regenerate it: {REGENERATE}"
    )


def test_every_command_and_option_is_in_the_reference():
    text = reference_markdown()
    for name in COMMANDS:
        assert f"## zmpwalk {name}\n" in text
    for option in ("`--view`", "`--robot`", "`--commands`", "`--trials`", "`--reference`"):
        assert option in text
