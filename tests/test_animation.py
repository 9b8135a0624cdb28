"""`flexarm animate`: the video has the frames and duration that fps and speed ask for, and the arm drawn in
each sampled frame is where the data put it (the deflected beam and payload, found in the decoded pixels)."""

import math

import numpy as np
import pytest

from flexarm import kinematics
from flexarm.cli import main
from flexarm.viz.animate import COLORS, ArmAnimator, animate, frame_times
from flexarm.viz.geometry import ArmGeometry, nice_scale

PAYLOAD_RGB = np.array([int(COLORS["payload"][k : k + 2], 16) for k in (1, 3, 5)])
SMALL = (480, 360)


@pytest.fixture(scope="module")
def geometry(short_runs):
    return ArmGeometry.from_run(short_runs["base"])


def _payload_pixels(image, tolerance=40):
    """(row, col) of the pixels within ``tolerance`` of the payload colour."""
    d = np.abs(image[..., :3].astype(int) - PAYLOAD_RGB).max(axis=-1)
    return np.argwhere(d <= tolerance)


def _nearest(pixels, point):
    return float(np.min(np.hypot(pixels[:, 1] - point[0], pixels[:, 0] - point[1]))) if len(pixels) else math.inf


def _blob_centre(pixels, point, radius=12):
    near = pixels[np.hypot(pixels[:, 1] - point[0], pixels[:, 0] - point[1]) < radius]
    return near[:, 1].mean(), near[:, 0].mean()


def test_frame_times_follow_fps_and_speed():
    t = frame_times(0.0, 0.5, fps=10, speed=0.5)
    np.testing.assert_allclose(t, np.linspace(0, 0.5, 11))
    assert len(frame_times(0.0, 10.0, 25, 1.0)) == 251
    assert len(frame_times(0.0, 10.0, 30, 4.0)) == 76  # 2.5 s of video at 30 fps


def test_gif_has_the_frames_and_duration_asked_for(short_runs, tmp_path):
    from PIL import Image

    out = tmp_path / "arm.gif"
    info = animate(short_runs["base"], out, fps=10, speed=0.5, size=SMALL, progress=False)
    assert info.frames == 11 and info.duration_s == pytest.approx(1.1)
    with Image.open(out) as gif:
        assert gif.n_frames == 11
        durations = []
        for k in range(gif.n_frames):
            gif.seek(k)
            durations.append(gif.info["duration"])
        assert gif.size == SMALL
    assert sum(durations) / 1000 == pytest.approx(info.duration_s)
    assert not list(tmp_path.glob(".*tmp*"))  # the temporary file was renamed, not left behind


def test_mp4_has_the_frames_and_duration_and_shows_the_payload_where_the_data_say(short_runs, geometry, tmp_path):
    import imageio_ffmpeg

    out = tmp_path / "arm.mp4"
    info = animate(short_runs["base"], out, fps=20, speed=1.0, size=SMALL, progress=False)
    assert info.frames == 11 and info.duration_s == pytest.approx(0.55)
    reader = imageio_ffmpeg.read_frames(str(out))
    meta = next(reader)
    assert meta["fps"] == pytest.approx(20) and tuple(meta["size"]) == SMALL
    frames = [np.frombuffer(f, np.uint8).reshape(SMALL[1], SMALL[0], 3) for f in reader]
    assert len(frames) == 11
    assert meta["duration"] == pytest.approx(info.duration_s, abs=0.06)
    # the same animator settings give the projection used for the video's frames
    probe = ArmAnimator(geometry, info.scale, SMALL)
    tip_values = geometry.modes.tip_values()
    for k in (0, 5, 10):
        probe.draw(info.times[k])
        q = geometry.at(info.times[k])
        tip = probe.project(kinematics.tip_position(q, geometry.L1, tip_values, info.scale))[0]
        assert _nearest(_payload_pixels(frames[k], tolerance=60), tip) <= 3, k


def test_drawn_deflection_matches_the_data_at_sampled_frames(geometry):
    """At sample times the drawn beam is the data's: its points are kinematics.beam2_points of the sample (a
    curve, not the chord to the tip), and the payload in the picture sits at the projected deflected tip,
    far from where an undeflected tip would be."""
    anim = ArmAnimator(geometry, None, SMALL)
    assert anim.auto and anim.scale == nice_scale(anim.scale) and anim.scale > 1
    tip_values = geometry.modes.tip_values()
    checked = 0
    for k in (30, 70, 90, 100):
        t = geometry.t[k]
        image = anim.frame(t)
        q = geometry.q[k]  # the sample itself
        xs, ys, zs = anim.beam2.get_data_3d()
        drawn = np.column_stack([xs, zs, -ys])  # plot axes (I, −K, J) back to (I, J, K)
        expected = kinematics.beam2_points(q, geometry.L1, np.linspace(0, 1, len(xs)), geometry.shapes(), anim.scale)
        np.testing.assert_allclose(drawn, expected, atol=1e-12)
        tip = anim.project(kinematics.tip_position(q, geometry.L1, tip_values, anim.scale))[0]
        rigid = anim.project(kinematics.tip_position(q, geometry.L1, tip_values, 0.0))[0]
        pixels = _payload_pixels(image)
        centre = _blob_centre(pixels, tip)
        assert math.hypot(centre[0] - tip[0], centre[1] - tip[1]) <= 2.0, (k, centre, tip)
        if math.hypot(*(tip - rigid)) > 16:  # deflection visible: no payload drawn at the undeflected tip
            assert _nearest(pixels, rigid) > 5
            checked += 1
    assert checked >= 2  # the test saw real, visible deflections


def test_auto_scale_makes_the_bending_visible_and_is_said_on_the_frame(geometry):
    anim = ArmAnimator(geometry, None, SMALL)
    shown = anim.scale * geometry.peak_tip_deflection() / geometry.reach()
    assert 0.15 / 2.5 < shown <= 0.15 + 1e-12
    texts = [t.get_text() for t in anim.fig.texts]
    assert f"deflection × {anim.scale:g} (auto)" in texts
    anim.draw(0.25)
    assert any(t.startswith("t =") and "0.250 s" in t for t in texts + [anim.clock.get_text()])
    assert "θ =" in anim.readout.get_text() and "φ =" in anim.readout.get_text()
    fixed = ArmAnimator(geometry, 3.0, SMALL)
    assert "deflection × 3" in [t.get_text() for t in fixed.fig.texts]


def test_rigid_model_is_drawn_straight_at_true_scale(short_runs, tmp_path):
    g = ArmGeometry.from_run(short_runs["rigid"])
    assert g.n == 0 and g.auto_scale() == 1.0 and g.peak_tip_deflection() == 0.0
    parts = g.parts(g.q[-1], 1.0)
    np.testing.assert_allclose(parts["beam2"], parts["undeflected"], atol=0)
    info = animate(short_runs["rigid"], tmp_path / "rigid.gif", fps=4, size=SMALL, progress=False)
    assert info.frames == 3 and info.scale == 1.0


def test_command_line_and_its_errors(short_runs, tmp_path, capsys):
    out = tmp_path / "a.gif"
    assert main(["animate", str(short_runs["base"]), "--out", str(out), "--fps", "4"]) == 0
    printed = capsys.readouterr()
    assert out.exists() and "3 frames at 4 fps" in printed.err and "chosen automatically" in printed.err
    assert "animate base 3/3 frames 100%" in printed.err  # progress while rendering
    assert printed.out.strip() == str(out)
    for args, said in (
        ([str(short_runs["two-mass"])], "two-mass model has no arm to draw"),
        ([str(tmp_path)], "has no run.json"),
        ([str(short_runs["base"]), "--out", str(tmp_path / "a.avi")], "must end in .mp4"),
        ([str(short_runs["base"]), "--fps", "0"], "--fps = 0 is out of range"),
        ([str(short_runs["base"]), "--speed", "-1"], "--speed = -1.0 is out of range"),
        ([str(short_runs["base"]), "--scale", "big"], "--scale = 'big' is invalid"),
    ):
        assert main(["animate", *args, "--quiet"]) == 2, args
        err = capsys.readouterr().err
        assert said in err and "Traceback" not in err, (args, err)


def test_a_run_of_another_structural_model_is_refused(short_runs):
    from flexarm.errors import ParameterError
    from flexarm.results import load_run

    result = load_run(short_runs["base"])
    result.metadata["config"]["model"]["case"] = 1
    with pytest.raises(ParameterError, match="model.case = 1"):
        ArmGeometry.from_result(result)
