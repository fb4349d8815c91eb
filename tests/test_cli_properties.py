"""Property tests of the CLI's input checks: any bad value of any option or configuration key
ends ``walk`` and ``stand`` with exit status 2 and one line naming the option or key, before
anything is simulated (in-process through ``zmpwalk.cli.main``, so each example is fast)."""

import dataclasses
import math
import tempfile
import typing
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from zmpwalk.cli import main
from zmpwalk.config import Config

SETTINGS = settings(
    max_examples=30, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)


def _keys() -> list[tuple[str, str, object, dict]]:
    """(section, key, type hint, bounds) of every configuration key."""
    cfg = Config()
    out = []
    for sec in dataclasses.fields(cfg):
        part = getattr(cfg, sec.name)
        hints = typing.get_type_hints(type(part))
        for f in dataclasses.fields(part):
            out.append((sec.name, f.name, hints[f.name], dict(f.metadata)))
    return out


KEYS = _keys()


def _toml(value) -> str:
    """A TOML literal for the values used here (numbers incl. nan/inf, text, lists, tables)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float) and math.isnan(value):
        return "nan"
    if isinstance(value, float) and math.isinf(value):
        return "inf" if value > 0 else "-inf"
    if isinstance(value, (int, float)):
        return repr(value)
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(value, list):
        return "[" + ", ".join(_toml(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{k} = {_toml(v)}" for k, v in value.items()) + "}"
    raise TypeError(value)


def _outside(meta: dict, integer: bool) -> list:
    """Numbers just outside the declared bounds."""
    step = 1 if integer else 1e-3
    out = []
    if meta.get("gt") is not None:
        out.append(meta["gt"] if integer is False else int(meta["gt"]))
    if meta.get("ge") is not None:
        out.append(meta["ge"] - step)
    if meta.get("lt") is not None:
        out.append(meta["lt"])
    if meta.get("le") is not None:
        out.append(meta["le"] + step)
    if meta.get("choices") is not None and integer:
        out.append(max(meta["choices"]) + 1)
    return out


def bad_values(hint, meta: dict) -> list:
    """Values no key of this type and range accepts."""
    nonsense = [{"a": 1}, [1, 2, 3, 4, 5]]
    args = typing.get_args(hint)
    if type(None) in args:  # an optional value (``float | None``): bad as its type is
        (hint,) = [a for a in args if a is not type(None)]
    if hint is bool:
        return [1, "yes", 0.5, *nonsense]
    if hint is str:
        return [3, True, "no-such-choice", *nonsense]
    if hint is int:
        return [1.5, "3", True, float("nan"), *_outside(meta, True), *nonsense]
    if hint is float:
        return [float("nan"), float("inf"), -float("inf"), "1.0", True,
                *(float(v) for v in _outside(meta, False)), *nonsense]  # fmt: skip
    args = typing.get_args(hint)  # a tuple of floats
    good = [0.0] * len(args)
    bad = [[], [0.0] * (len(args) + 1), 0.5, [float("nan"), *good[1:]], ["x", *good[1:]]]
    return bad + [[v, *good[1:]] for v in _outside(meta, False)]


@st.composite
def a_bad_key(draw):
    section, key, hint, meta = draw(st.sampled_from(KEYS))
    value = draw(st.sampled_from(bad_values(hint, meta)))
    return section, key, value


def _run(argv: list[str], capsys) -> tuple[int, str]:
    code = main(argv)
    err = capsys.readouterr().err
    return code, err


def _assert_rejected(code: int, err: str, name: str) -> None:
    assert code == 2, err
    assert "Traceback" not in err and name in err, err
    assert len(err.strip().splitlines()) <= 10  # argparse: usage lines plus the error line


@pytest.mark.parametrize("command", ["walk", "stand"])
@SETTINGS
@given(bad=a_bad_key())
def test_any_bad_config_value_is_refused_naming_the_key(command, bad, capsys):
    section, key, value = bad
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "bad.toml"
        path.write_text(f"[{section}]\n{key} = {_toml(value)}\n")
        argv = [command, "--config", str(path), "--out", f"{tmp}/run", "--no-progress"]
        code, err = _run(argv, capsys)
        _assert_rejected(code, err, f"{section}.{key}")
        assert not (Path(tmp) / "run").exists()  # nothing was simulated


def test_every_config_key_refuses_a_bad_value(capsys, tmp_path):
    """Each key once, with the first bad value of its type (the property test samples)."""
    for section, key, hint, meta in KEYS:
        path = tmp_path / f"{section}.{key}.toml"
        path.write_text(f"[{section}]\n{key} = {_toml(bad_values(hint, meta)[0])}\n")
        code, err = _run(["walk", "--config", str(path), "--out", str(tmp_path / "run")], capsys)
        _assert_rejected(code, err, f"{section}.{key}")
    unknown = tmp_path / "unknown.toml"
    unknown.write_text("[engine]\nsteps = 2\nsteps_typo = 3\n")
    code, err = _run(["walk", "--config", str(unknown), "--out", str(tmp_path / "run")], capsys)
    _assert_rejected(code, err, "engine.steps_typo")


NUMBER_TEXT = st.sampled_from(["nan", "inf", "-inf", "abc", "", "1e999", "0x10", "--"])
WALK_OPTIONS = {
    "--speed": st.one_of(NUMBER_TEXT, st.floats(1.001, 1e6).map(repr)),
    "--lateral": st.one_of(NUMBER_TEXT, st.floats(-1e6, -1.001).map(repr)),
    "--turn": st.one_of(NUMBER_TEXT, st.floats(3.001, 1e300).map(repr)),
    "--steps": st.one_of(NUMBER_TEXT, st.sampled_from(["0", "-1", "1.5", "10001", "1e3"])),
    "--seed": st.one_of(NUMBER_TEXT, st.integers(-10**9, -1).map(str)),
    "--push": st.sampled_from(["1,2", "1,2,3,-1", "x,0,0,1", "1,1e308,0,0.1", "-1,0,0,1",
                               "nan,0,0,1", "1,0,inf,1", "1,0,0,0", ""]),
    "--controller": st.sampled_from(["pid", "", "LMPC"]),
    "--sensors": st.sampled_from(["perfect", ""]),
    "--terrain": st.sampled_from(["uneven", "ice", ""]),
    "--config": st.sampled_from(["/no/such/file.toml", "/dev/zero", "/"]),
    "--out": st.sampled_from(["", "/proc/zmpwalk", "/dev/null/x"]),
}  # fmt: skip
STAND_OPTIONS = {
    "--duration": st.one_of(NUMBER_TEXT, st.sampled_from(["0", "-1", "0.004", "601", "1e9"])),
    "--push": WALK_OPTIONS["--push"],
    "--sensors": WALK_OPTIONS["--sensors"],
    "--terrain": WALK_OPTIONS["--terrain"],
    "--ground": st.sampled_from(["rough", "ice"]),
    "--config": WALK_OPTIONS["--config"],
    "--out": WALK_OPTIONS["--out"],
}


@st.composite
def a_bad_option(draw, options):
    name = draw(st.sampled_from(sorted(options)))
    return name, draw(options[name])


def _check_option(command: str, name: str, value: str, capsys, tmp: str) -> None:
    argv = [command, "--no-progress"]
    if name != "--out":
        argv += ["--out", f"{tmp}/run"]
    argv += [f"{name}={value}"]
    code, err = _run(argv, capsys)
    if name == "--out" and value:
        assert code == 4 and "--out" in err and "Traceback" not in err, err
        return
    _assert_rejected(code, err, value if name == "--config" else name)  # a file: its name
    assert not (Path(tmp) / "run" / "metrics.json").exists()


@SETTINGS
@given(bad=a_bad_option(WALK_OPTIONS))
def test_any_bad_walk_option_is_refused_naming_it(bad, capsys):
    with tempfile.TemporaryDirectory() as tmp:
        _check_option("walk", *bad, capsys, tmp)


@SETTINGS
@given(bad=a_bad_option(STAND_OPTIONS))
def test_any_bad_stand_option_is_refused_naming_it(bad, capsys):
    with tempfile.TemporaryDirectory() as tmp:
        _check_option("stand", *bad, capsys, tmp)
