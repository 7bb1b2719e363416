"""``fx.animate`` and ``flexaero animate``: a short GIF has its frames, its size, and they move."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

import flexaero_sym as fx
from flexaero_sym.cli import main
from flexaero_sym.plain_data import json_ready
from flexaero_sym.toml_text import dumps as toml_dumps
from flexaero_sym.explore import explorer
from flexaero_sym.explore.animation import fly


def frames_of(path):
    with Image.open(path) as image:
        out = []
        for k in range(image.n_frames):
            image.seek(k)
            out.append(np.asarray(image.convert("RGB"), dtype=np.int16))
        return image.size, out


def test_gif_has_the_frames_and_size_asked_for_and_they_differ(tmp_path):
    path = fx.animate("paper_2boom", tmp_path / "swing.gif", t_end=400.0, frames=4, dpi=40)
    size, frames = frames_of(path)
    assert size == (8 * 40, round(4.5 * 40))
    assert len(frames) == 4
    # the booms swing from their neutral angles toward the trim and the cursor moves: no two frames alike
    for a in range(4):
        for b in range(a + 1, 4):
            assert np.abs(frames[a] - frames[b]).sum() > 0


def test_the_flight_starts_at_rest_and_deflects_like_the_simulation():
    flight = fly("paper_2boom", t_end=300.0, frames=3)
    assert flight.t.tolist() == [0.0, 150.0, 300.0]
    np.testing.assert_array_equal(flight.angles[0], 0.0)  # the neutral, unloaded craft at t = 0
    # the drag bends boom 1 (at +135 deg) and boom 2 (at -135 deg) toward each other's mirror image
    assert flight.angles[-1, 1] == pytest.approx(-flight.angles[-1, 2], rel=1e-6)
    assert np.all(flight.torque == 0.0)
    assert flight.dynamic_pressure == pytest.approx(0.5 * 6.7e-9 * 8300.0**2)


def test_spatial_model_is_drawn_in_perspective(tmp_path):
    path = fx.animate("six_boom_example", tmp_path / "six.gif", t_end=20.0, frames=2, dpi=30)
    size, frames = frames_of(path)
    assert len(frames) == 2 and size == (240, 135)


def test_mp4_without_ffmpeg_says_so(tmp_path, monkeypatch):
    from matplotlib import animation

    monkeypatch.setattr(animation.writers, "is_available", lambda name: False)
    with pytest.raises(fx.OptionalDependencyError, match="ffmpeg"):
        fx.animate("paper_2boom", tmp_path / "swing.mp4", t_end=10.0, frames=2)


def test_bad_requests_are_named(tmp_path):
    with pytest.raises(fx.InvalidInputError, match=r"\.gif or \.mp4"):
        fx.animate("paper_2boom", tmp_path / "swing.avi", t_end=10.0)
    with pytest.raises(fx.InvalidInputError, match="t_end: required"):
        fx.animate("paper_2boom", tmp_path / "swing.gif")
    with pytest.raises(fx.ConfigError, match="orbit"):
        fx.animate("paper_2boom", tmp_path / "swing.gif", closed_loop=True)


def test_command_line_animates_the_closed_loop_pass(tmp_path, capsys):
    cfg = fx.load_config("paper_2boom_pass").with_values({"orbit.window": [-30.0, 30.0]})
    config = tmp_path / "short_pass.toml"
    config.write_text(toml_dumps(json_ready(cfg.to_dict())))
    out = tmp_path / "pass.gif"
    assert main(["animate", str(config), "--pass", "--frames", "3", "--fps", "5", "--out", str(out)]) == 0
    assert capsys.readouterr().out.strip() == f"animation: {out}"
    assert frames_of(out)[0] == (800, 450) and len(frames_of(out)[1]) == 3


def test_command_line_errors_are_one_line(tmp_path, capsys):
    assert main(["animate", "paper_2boom", "--out", str(tmp_path / "a.gif")]) == 2
    assert capsys.readouterr().err.strip() == "flexaero animate: error: t_end: required for a configuration " \
                                              "without [orbit] (s)"
    assert main(["explore", "no_such_configuration", "--no-browser"]) == 2
    assert "no_such_configuration" in capsys.readouterr().err


def test_command_line_explore_passes_its_arguments(monkeypatch):
    calls = []
    monkeypatch.setattr(explorer, "explore", lambda *a, **k: calls.append((a, k)))
    assert main(["explore", "paper_2boom_pass", "--port", "0", "--no-browser", "--backend", "numpy"]) == 0
    assert main(["explore"]) == 0
    assert calls == [(("paper_2boom_pass",), {"port": 0, "open_browser": False, "background": False,
                                             "backend": "numpy"}),
                     ((None,), {"port": 8050, "open_browser": True, "background": False, "backend": None})]
