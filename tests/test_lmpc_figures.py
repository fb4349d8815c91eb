"""Figures 6 and 8 (Laguerre LMPC) and the LMPC configuration section."""

import json

import pytest

from zmpwalk.figures import FIGURES


@pytest.mark.slow
def test_fig6_tracks_omnidirectional_steps(tmp_path):
    from zmpwalk.figures import fig6

    assert FIGURES["fig6"] == "zmpwalk.figures.fig6"
    numbers = fig6.make(tmp_path)
    assert (tmp_path / "fig6.png").stat().st_size > 10_000
    json.dumps(numbers)
    assert numbers["zmp_rmse_x_m"] < 5e-3 and numbers["zmp_rmse_y_m"] < 5e-3
    assert numbers["final_com_error_m"] < 1e-3
    assert numbers["closed_loop_spectral_radius"] < 1.0


@pytest.mark.slow
def test_fig8_zmp_touches_the_bound_and_does_not_cross_it(tmp_path):
    from zmpwalk.figures import fig8

    assert FIGURES["fig8"] == "zmpwalk.figures.fig8"
    numbers = fig8.make(tmp_path)
    assert (tmp_path / "fig8.png").stat().st_size > 10_000
    json.dumps(numbers)
    assert numbers["fraction_ticks_zmp_on_bound"] > 0.02  # it touches...
    assert numbers["max_realised_violation_m"] <= 1e-7  # ...and does not cross
    assert numbers["zmp_max_error_y_m"] == pytest.approx(0.045, abs=1e-6)
    assert numbers["fallbacks"] == 0 and numbers["fraction_ticks_active"] > 0.02


