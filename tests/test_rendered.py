"""Vision in the loop: rendered frames and the detector as an eye's measurement source.

Rendered twins meet their ideal base's [expect]; no frame is rendered or searched during a
saccade (nor during a scan move); the rendered source's image errors match K_im; the camera
model from a lens and a sensor; ``oculomotor detect`` on a video file; bad input."""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import cv2
import numpy as np
import pytest

import oculomotor
from oculomotor.cli import main
from oculomotor.errors import ConfigError
from oculomotor.models.kinematics import Pinhole
from oculomotor.sim.metrics import check_expectations
from oculomotor.sim.parts import EyePose, IdealSource, Scene
from oculomotor.sim.run import rendered_sources
from oculomotor.vision import Background, Disc, Renderer

ROOT = Path(__file__).resolve().parents[1]
RENDERED = sorted((ROOT / "scenarios" / "rendered").glob("*.toml"))


def test_there_are_rendered_twins_of_two_paper_scenarios_and_a_head_one():
    bases = {oculomotor.load_scenario(p).name for p in RENDERED}
    assert {"sinusoid-0.60hz-rendered", "accel-100-rendered"} <= bases
    assert any(len(oculomotor.load_scenario(p).eyes) == 2 for p in RENDERED)


@pytest.mark.parametrize("path", RENDERED, ids=lambda p: p.stem)
def test_a_rendered_twin_meets_its_ideal_bases_expectations(path, default_law_cache):
    twin = oculomotor.load_scenario(path)
    base_ref = path.read_text().split('base = "', 1)[1].split('"', 1)[0]
    base = oculomotor.load_scenario(path.parent / base_ref)
    assert base.camera.kind.value == "ideal" and twin.camera.kind.value == "rendered"
    assert twin.expectations == base.expectations and twin.expectations
    assert (twin.duration_s, twin.seed, twin.targets) == (base.duration_s, base.seed, base.targets)
    res = oculomotor.simulate(twin, stream=None)
    failed = [c for c in check_expectations(twin, res) if not c.passed]
    assert not failed, failed


def test_no_frame_is_processed_in_a_saccade(default_law_cache):
    sc = oculomotor.load_scenario(ROOT / "scenarios" / "rendered" / "sinusoid-0.60hz.toml")
    sources = rendered_sources(sc)
    res = oculomotor.simulate(sc, sources=sources, stream=None)
    counts = res.frames_processed["left"]
    assert res.saccades("left"), "the run must saccade for this to mean anything"
    assert counts["saccade"] == 0
    # a tick that starts and ends in a saccade is blind (the onset tick's frame was taken by
    # pursuit before the saccade began; the landing tick's by reacquire after it ended)
    sacc = res.eyes["left"].mode == oculomotor.Mode.SACCADE.value
    blind = int(np.sum(sacc[1:] & sacc[:-1]))
    assert blind > 0
    # the source rendered and searched exactly the frames the eye took in
    assert sources["left"].frames == sum(counts.values()) == len(res.t) - blind
    assert sources["left"].found > 0.9 * sources["left"].frames


def test_scan_moves_process_no_frame(default_law_cache):
    sc = oculomotor.load_scenario(ROOT / "scenarios" / "head" / "search-then-track.toml")
    sc = dataclasses.replace(
        sc,
        duration_s=4.0,
        camera=dataclasses.replace(sc.camera, kind=oculomotor.scenario.model.CameraKind.RENDERED),
    )
    sources = rendered_sources(sc)
    res = oculomotor.simulate(sc, sources=sources, stream=None)
    for eye in ("left", "right"):
        tr = res.eyes[eye]
        scanning = int(np.sum(tr.mode == 0))
        # while scanning, only the dwell frames are taken in (moves are ballistic)
        assert 0 < res.frames_processed[eye]["scan"] < scanning
        assert sources[eye].frames == sum(res.frames_processed[eye].values())


def test_rendered_source_agrees_with_k_im():
    sc = oculomotor.load_scenario(ROOT / "scenarios" / "rendered" / "sinusoid-0.60hz.toml")
    (src,) = rendered_sources(sc).values()
    ideal = IdealSource(src.pinhole, 0.0, np.random.default_rng(0))
    scene = Scene(sc.targets)
    mount = sc.eyes[0].mount
    rng = np.random.default_rng(3)
    errs = []
    for t in np.linspace(0.0, 3.0, 25):
        at = scene.at(float(t))
        pose = EyePose(mount, float(rng.uniform(-0.12, 0.12)), float(rng.uniform(-0.08, 0.08)))
        a, b = src.observe(at, pose), ideal.observe(at, pose)
        assert (a is None) == (b is None)
        if a is not None:
            errs.append(math.hypot(a.d_psi_rad - b.d_psi_rad, a.d_theta_rad - b.d_theta_rad))
    assert errs and math.degrees(max(errs)) < 0.02  # ~1/4 px at 640 px over 50 deg


def test_camera_model_from_a_lens_and_a_sensor(tmp_path):
    flea = oculomotor.load_plant(ROOT / "plants" / "ptu-d46-17.5.toml")
    h, v = (math.degrees(x) for x in flea.camera.field_of_view_rad)
    assert (flea.camera.width_px, flea.camera.height_px) == (1024, 768)
    assert h == pytest.approx(43.6, abs=0.05) and v == pytest.approx(33.4, abs=0.05)
    text = (ROOT / "plants" / "ptu-d46-17.5.toml").read_text()
    only_lens = tmp_path / "lens.toml"
    only_lens.write_text(text.replace("sensor_width_mm = 4.8\n", ""))
    with pytest.raises(ConfigError, match=r"camera\.sensor_width_mm"):
        oculomotor.load_plant(only_lens)
    both = tmp_path / "both.toml"
    both.write_text(
        text.replace("focal_length_mm = 6.0", "focal_length_mm = 6.0\nfov_h_deg = 40.0")
    )
    with pytest.raises(ConfigError, match="fov_h_deg"):
        oculomotor.load_plant(both)


def _video(path: Path, truth: list) -> None:
    p = Pinhole(1024, 768, 2 * math.atan(2.4 / 6.0))
    r = Renderer(p, Background("texture"), noise_std=2.0, rng=1)
    w = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), 30, (1024, 768), isColor=False)
    assert w.isOpened()
    for d in truth:
        w.write(r.render([] if d is None else [Disc(d[0], d[1], math.radians(1.5))]))
    w.release()


def test_detect_command_on_a_video_file(tmp_path, capsys):
    truth = [(math.radians(2.0 * k), math.radians(-1.0)) if k != 3 else None for k in range(6)]
    path = tmp_path / "clip.avi"
    _video(path, truth)
    assert main(["detect", str(path), "--json"]) == 0
    rows = [json.loads(line) for line in capsys.readouterr().out.splitlines()]
    assert [r["frame"] for r in rows] == list(range(6))
    for r, t in zip(rows, truth, strict=True):
        assert r["found"] is (t is not None)
        if t is not None:
            assert r["d_psi_deg"] == pytest.approx(math.degrees(t[0]), abs=0.02)
            assert r["d_theta_deg"] == pytest.approx(math.degrees(t[1]), abs=0.02)
            assert 0.5 <= r["confidence"] <= 1.0
    assert main(["detect", str(path), "--max-frames", "2"]) == 0
    assert len(capsys.readouterr().out.splitlines()) == 2


def test_detect_command_refuses_bad_sources(tmp_path, capsys):
    assert main(["detect", str(tmp_path / "nope.avi")]) == 2
    assert "nope.avi" in capsys.readouterr().err
    junk = tmp_path / "junk.avi"
    junk.write_bytes(b"not a video at all")
    assert main(["detect", str(junk)]) == 2
    assert "junk.avi" in capsys.readouterr().err
    assert main(["detect", str(junk), "--max-frames", "0"]) == 2


def test_bad_rendered_camera_keys_are_refused(tmp_path):
    text = (ROOT / "scenarios" / "rendered" / "sinusoid-0.60hz.toml").read_text()
    for line, key in (
        ("background_level = 250.0", r"camera\.background_level"),
        ("distractors = -1", r"camera\.distractors"),
        ('background = "stars"', r"camera\.background"),
        ("sensor_noise = 100.0", r"camera\.sensor_noise"),
    ):
        f = tmp_path / "bad.toml"
        body = text.replace('background = "texture"\n', "").replace("sensor_noise = 2.0\n", "")
        f.write_text(body.replace('kind = "rendered"', f'kind = "rendered"\n{line}'))
        # the twin's base is a path relative to the file: put the base beside it
        f.write_text(f.read_text().replace("../paper/", str(ROOT / "scenarios" / "paper") + "/"))
        with pytest.raises(ConfigError, match=key):
            oculomotor.load_scenario(f)


def test_scenario_base_is_checked(tmp_path):
    f = tmp_path / "twin.toml"
    f.write_text('[scenario]\nname = "twin"\nbase = "missing.toml"\n')
    with pytest.raises(ConfigError, match=r"scenario\.base"):
        oculomotor.load_scenario(f)
    loop = tmp_path / "loop.toml"
    loop.write_text('[scenario]\nname = "loop"\nbase = "loop.toml"\n')
    with pytest.raises(ConfigError, match="without loops"):
        oculomotor.load_scenario(loop)


def test_a_target_radius_must_clear_the_eyes(tmp_path):
    text = (ROOT / "scenarios" / "paper" / "sinusoid-0.60hz.toml").read_text()
    f = tmp_path / "big.toml"
    f.write_text(text.replace("range_m = 2.0", "range_m = 2.0\nradius_m = 2.5"))
    with pytest.raises(ConfigError, match=r"targets\[0\]\.radius_m"):
        oculomotor.load_scenario(f)
    f.write_text(text.replace("range_m = 2.0", "range_m = 2.0\nradius_m = -0.1"))
    with pytest.raises(ConfigError, match=r"targets\[0\]\.radius_m"):
        oculomotor.load_scenario(f)
