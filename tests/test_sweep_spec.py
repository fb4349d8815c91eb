"""Campaign specs (zmpwalk.campaign.spec/pushes/values), the results store and the report's
survival threshold: no simulation."""

from __future__ import annotations

import math

import pandas as pd
import pytest

from zmpwalk.campaign import ResultStore, SpecError, load_spec, parse_spec, read_results
from zmpwalk.campaign.report import survival_threshold
from zmpwalk.cli import main
from zmpwalk.gait.config import GaitConfig

ISSUE_EXAMPLE = """\
config = "base.toml"            # optional, relative to the spec
[axes]
"engine.steps" = [12]
"engine.controller" = ["preview", "lmpc-constrained"]
"sensors.seed" = [0, 1]
[pushes]                        # one push per run, crossed with the axes
impulse_ns = [1.0, 2.0]         # force = impulse / duration
direction_deg = [0, 90, 180, 270]   # 0 = forward (+x), 90 = left (+y)
phase = ["single_start", "single_mid", "double"]   # of the first full step after t = 2.5 s
duration_s = 0.1
"""


def _write(tmp_path, text, name="spec.toml"):
    path = tmp_path / name
    path.write_text(text)
    return path


def test_issue_example(tmp_path):
    (tmp_path / "base.toml").write_text('[engine]\nspeed = 0.14\n')
    spec = load_spec(_write(tmp_path, ISSUE_EXAMPLE))
    assert len(spec.runs) == 1 * 2 * 2 * 2 * 4 * 3
    assert len({r.key for r in spec.runs}) == len(spec.runs)
    assert all(r.config["engine"]["speed"] == 0.14 for r in spec.runs)  # the base config
    # the first full step after 2.5 s, from the gait timing: single support of step j begins at
    # initial_stand + initial_shift + j (single + double)
    g = GaitConfig()
    begins = [g.initial_stand_s + g.initial_shift_s + j * (g.single_support_s + g.double_support_s)
              for j in range(12)]  # fmt: skip
    begin = min(b for b in begins if b >= 2.5 - 1e-9)
    expected = {"single_start": begin, "single_mid": begin + g.single_support_s / 2,
                "double": begin + g.single_support_s}  # fmt: skip
    for run in spec.runs:
        push = run.push
        assert push["start_s"] == pytest.approx(expected[run.axes["push.phase"]], abs=1e-9)
        angle = math.radians(run.axes["push.direction_deg"])
        magnitude = run.axes["push.impulse_ns"] / 0.1
        assert push["force_n"][0] == pytest.approx(magnitude * math.cos(angle), abs=1e-8)
        assert push["force_n"][1] == pytest.approx(magnitude * math.sin(angle), abs=1e-8)
        assert push["duration_s"] == 0.1
    # the key is the resolved run: the same spec gives the same keys
    again = load_spec(tmp_path / "spec.toml")
    assert [r.key for r in again.runs] == [r.key for r in spec.runs]


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ('[axes]\n"engine.nope" = [1]\n', "unknown config key engine.nope"),
        ('[axes]\n"engin.speed" = [1]\n', "unknown config section 'engin'"),
        ('[axes]\n"engine.controller" = ["preview", "pid"]\n', "axes.engine.controller[1]"),
        ('[axes]\n"engine.speed" = [0.1, 5.0]\n', "out of range"),
        ('[axes]\n"engine.steps" = { start = 1, stop = 3 }\n', "a range table"),
        ('[axis]\n"engine.speed" = 0.1\n', "unknown key axis"),
        ("[pushes]\nimpulse_ns = 1\ndirection_deg = 0\nphase = 'single'\n", "pushes.phase"),
        ("[pushes]\nimpulse_ns = 1\nforce_n = 3\ndirection_deg = 0\ntime_s = 1\n", "exactly one"),
        ("[pushes]\nimpulse_ns = 1\ndirection_deg = 0\ntime_s = 1\nangle = 3\n", "pushes.angle"),
        ("[pushes]\nimpulse_ns = -1\ndirection_deg = 0\ntime_s = 1\n", "pushes.impulse_ns"),
        ("[pushes]\nimpulse_ns = 1\ndirection_deg = 0\ntime_s = 1\nduration_s = 0\n", "duration"),
        ('[axes]\n"engine.steps" = 4\n[pushes]\nimpulse_ns = 1\ndirection_deg = 0\n'
         'phase = "double"\n', "no full step begins"),
        ('[axes]\n"engine.steps" = 4\n[pushes]\nimpulse_ns = 1\ndirection_deg = 0\ntime_s = 9\n',
         "starts after the walk ends"),
        ('[axes]\n"engine.speed" = { low = 0.0, high = 0.2 }\n', "can only be sampled"),
        ('[sampling]\nmode = "random"\n', "sampling.samples"),
        ('[sampling]\nmode = "latin"\n', "sampling.mode"),
        ('config = "missing.toml"\n', "missing.toml"),
    ],
)
def test_spec_errors_name_the_key(tmp_path, text, message):
    with pytest.raises(SpecError, match=message.replace("[", r"\[").replace("(", r"\(")):
        load_spec(_write(tmp_path, text))


def test_cli_spec_error_runs_nothing(tmp_path, capsys):
    spec = _write(tmp_path, '[axes]\n"engine.controller" = ["preview", "pd"]\n')
    out = tmp_path / "out"
    assert main(["sweep", str(spec), "--out", str(out), "--workers", "0"]) == 2
    assert "axes.engine.controller[1] = 'pd'" in capsys.readouterr().err
    assert not out.exists()


def test_ranges_and_random_sampling():
    grid = parse_spec({"axes": {"engine.speed": {"start": 0.0, "stop": 0.2, "step": 0.05},
                                "sensors.seed": {"start": 0, "stop": 4, "num": 3}}})  # fmt: skip
    assert sorted({r.axes["engine.speed"] for r in grid.runs}) == [0.0, 0.05, 0.1, 0.15, 0.2]
    assert sorted({r.config["sensors"]["seed"] for r in grid.runs}) == [0, 2, 4]
    data = {"axes": {"engine.speed": {"low": 0.05, "high": 0.2}, "sensors.seed": [0, 1, 2]},
            "pushes": {"force_n": {"low": 0.0, "high": 30.0}, "direction_deg": [0, 180],
                       "time_s": 1.5},
            "sampling": {"mode": "random", "samples": 8, "seed": 7}}  # fmt: skip
    a, b = parse_spec(data), parse_spec(data)
    assert [r.key for r in a.runs] == [r.key for r in b.runs]  # seeded
    assert len(a.runs) == 8
    assert all(0.05 <= r.axes["engine.speed"] <= 0.2 for r in a.runs)
    assert all(0 <= r.axes["push.force_n"] <= 30 for r in a.runs)
    more = parse_spec({**data, "sampling": {"mode": "random", "samples": 12, "seed": 7}})
    assert [r.key for r in more.runs[:8]] == [r.key for r in a.runs]  # samples extend
    other = parse_spec({**data, "sampling": {"mode": "random", "samples": 8, "seed": 8}})
    assert {r.key for r in other.runs} != {r.key for r in a.runs}


def test_store_unifies_schemas_and_keeps_the_successful_row(tmp_path):
    store = ResultStore(tmp_path / "results.parquet")
    store.append([{"run_key": "a", "fell": None, "x": 1.0, "error": "KilledWorker: lost"}])
    store.append([{"run_key": "b", "fell": False, "x": 2.0, "error": None, "qp_ticks": 5}])
    store.append([{"run_key": "a", "fell": True, "x": 3.0, "error": None}])
    table = read_results(tmp_path)
    assert sorted(table["run_key"]) == ["a", "b"]
    assert table.set_index("run_key").loc["a", "x"] == 3.0  # the successful row of "a"
    assert store.compact() == 2
    assert len(store.parts()) == 1
    plain = pd.read_parquet(tmp_path / "results.parquet")  # one schema: every column is there
    assert set(plain.columns) >= {"run_key", "x", "qp_ticks", "fell", "error"}
    assert sorted(plain["run_key"]) == ["a", "b"]


def test_survival_threshold():
    rows = pd.DataFrame({"push.impulse_ns": [1, 1, 2, 2, 3, 3, 4],
                         "survived": [True, True, True, True, False, True, True]})  # fmt: skip
    assert survival_threshold(rows, "push.impulse_ns") == 2.0  # 3 has a fall, 4 does not count
    rows.loc[0, "survived"] = False
    assert survival_threshold(rows, "push.impulse_ns") is None
