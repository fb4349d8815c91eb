"""Configuration: defaults, TOML loading, rejection of unknown keys and out-of-range values."""

import pytest

from zmpwalk.cli import main
from zmpwalk.config import Config, ConfigError, config_from_mapping, config_to_mapping, load_config
from zmpwalk.control.config import LMPCConfig


def test_defaults_are_the_papers():
    cfg = Config()
    assert cfg.model.ts == 0.01
    assert cfg.preview.horizon == 100
    assert cfg.lmpc.n == 15 and cfg.lmpc.alpha == 0.8
    assert cfg.estimation.fsr_delay_samples == 5


def test_toml_roundtrip(tmp_path):
    path = tmp_path / "c.toml"
    path.write_text(
        "[model]\ncom_height = 0.25\n[lmpc]\nfoot_size = [0.1, 0.05]\nsolver = 'penalty'\n"
    )
    cfg = load_config(path)
    assert cfg.model.com_height == 0.25
    assert cfg.lmpc.foot_size == (0.1, 0.05)
    assert cfg.lmpc.solver == "penalty"
    assert cfg.preview.horizon == 100  # untouched default
    assert config_from_mapping(config_to_mapping(cfg)) == cfg


@pytest.mark.parametrize(
    "text, words",
    [
        ("[model]\ncom_hieght = 0.25\n", ["model.com_hieght", "com_height"]),
        ("[modle]\nts = 0.01\n", ["modle"]),
        ("[model]\nts = -0.01\n", ["model.ts", "> 0"]),
        ("[lmpc]\nalpha = 1.0\n", ["lmpc.alpha", "< 1"]),
        ("[lmpc]\nsolver = 'magic'\n", ["lmpc.solver", "'exact'"]),
        ("[preview]\nhorizon = 2.5\n", ["preview.horizon", "integer"]),
        ("[lmpc]\nfoot_size = [0.1]\n", ["lmpc.foot_size", "2 values"]),
    ],
)
def test_bad_toml_names_the_key(tmp_path, text, words):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(ConfigError) as info:
        load_config(path)
    for w in words:
        assert w in str(info.value)


def test_direct_construction_is_validated():
    with pytest.raises(ValueError, match="alpha"):
        LMPCConfig(alpha=-0.1)
    with pytest.raises(ValueError, match="nan"):
        LMPCConfig(r=float("nan"))


def test_cli_config_reports_bad_file(tmp_path, capsys):
    path = tmp_path / "bad.toml"
    path.write_text("[model]\nts = 0\n")
    assert main(["config", "--config", str(path)]) == 2
    assert "model.ts" in capsys.readouterr().err
    assert main(["config"]) == 0


def test_shipped_config_files_load():
    """Every TOML under configs/ is a valid configuration (they are documented recipes)."""
    from pathlib import Path

    from zmpwalk.config import load_config

    files = sorted((Path(__file__).parent.parent / "configs").glob("*.toml"))
    assert files
    for path in files:
        cfg = load_config(path)
        assert cfg.engine.controller in ("preview", "lmpc", "lmpc-constrained")
    paper = load_config(Path(__file__).parent.parent / "configs" / "paper-loop.toml")
    assert paper.engine.feedback_gain == 1.0 and paper.engine.command_from == "controlled"
