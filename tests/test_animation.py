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
    from flexarm.viz.html_viewer import write_viewer

    assert g.deflection_table()["A"].shape == (2, 0, 13 + 25)  # nothing bends: no flexible coordinate
    assert write_viewer([short_runs["rigid"]], tmp_path / "rigid.html").stat().st_size > 0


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
        ([str(short_runs["base"]), "--fps", "0"], "--fps 0 is out of range"),
        ([str(short_runs["base"]), "--speed", "-1"], "--speed -1.0 is out of range"),
        ([str(short_runs["base"]), "--scale", "big"], "--scale 'big' is invalid"),
    ):
        assert main(["animate", *args, "--quiet"]) == 2, args
        err = capsys.readouterr().err
        assert said in err and "Traceback" not in err, (args, err)



def test_animate_from_python_names_its_keywords_and_the_names_it_is_given(short_runs, tmp_path):
    """animate() said "out '...' is a symbolic link" whatever names= it was given, and checked fps and speed without
    them: now every message names what the caller gave -- the keyword by default, the option flexarm animate
    passes; nothing is written through the link."""
    from flexarm.errors import ParameterError

    theirs = tmp_path / "theirs.gif"
    theirs.write_bytes(b"the user's picture")
    link = tmp_path / "a.gif"
    link.symlink_to(theirs)
    with pytest.raises(ParameterError, match=r"^out '.*a\.gif' is a symbolic link"):
        animate(short_runs["base"], link, fps=4, progress=False)
    options = {"scale": "--scale", "fps": "--fps", "speed": "--speed", "out": "--out"}
    with pytest.raises(ParameterError, match=r"^--out '.*a\.gif' is a symbolic link"):
        animate(short_runs["base"], link, fps=4, progress=False, names=options)
    with pytest.raises(ParameterError, match=r"^fps = 0 is out of range"):
        animate(short_runs["base"], tmp_path / "b.gif", fps=0, progress=False)
    with pytest.raises(ParameterError, match=r"^--fps 0 is out of range"):
        animate(short_runs["base"], tmp_path / "b.gif", fps=0, progress=False, names=options)
    assert theirs.read_bytes() == b"the user's picture" and not (tmp_path / "b.gif").exists()


def test_the_default_video_path_a_link_is_refused_naming_out(short_runs, tmp_path, capsys):
    """flexarm animate RUN (no --out) into a run folder whose default video is a link was told of "out '...'", a
    keyword the command has not: the message names --out, the option that gives another file."""
    import shutil

    from flexarm.viz.animate import default_output

    run = tmp_path / "base"
    shutil.copytree(short_runs["base"], run)
    theirs = tmp_path / "theirs.bin"
    theirs.write_bytes(b"the user's")
    default_output(run).symlink_to(theirs)
    assert main(["animate", str(run), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err == f"flexarm: error: --out {str(default_output(run))!r} is a symbolic link: flexarm neither writes " \
                  "through nor replaces a link it did not make; give the path of the file itself\n", err
    assert theirs.read_bytes() == b"the user's"

def test_a_speed_that_would_need_more_frames_than_allowed_is_one_line(short_runs, tmp_path, capsys):
    """--speed 1e-9 (a slow motion typed without thinking) asked for ~1e9 frames of the short run: NumPy's
    MemoryError for the frame times, a traceback.  Refused before rendering, naming --speed, the frames it would
    need, the limit and the smallest speed allowed."""
    from flexarm.viz.animate import MAX_FRAMES

    out = tmp_path / "a.gif"
    assert main(["animate", str(short_runs["base"]), "--out", str(out), "--speed", "1e-9", "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("flexarm: error: --speed 1e-09 is out of range") and err.count("\n") == 1, err
    assert f"at most {MAX_FRAMES:,}" in err and "--fps 25" in err and "must be >= " in err
    assert not out.exists()


def test_a_run_of_another_structural_model_is_refused(short_runs):
    from flexarm.errors import ParameterError
    from flexarm.results import load_run

    result = load_run(short_runs["base"])
    result.metadata["config"]["model"]["case"] = 3
    with pytest.raises(ParameterError, match="model.case = 3 is not a model the viewers draw"):
        ArmGeometry.from_result(result)


# --------------------------------------------------------------------------- case 1: both beams bend
def _columns(result, names):
    return np.column_stack([np.asarray(result.data[c], dtype=float) for c in names])


@pytest.fixture(scope="module")
def case1(viewer_runs):
    return ArmGeometry.from_run(viewer_runs["case1"])


def test_case1_drawn_tip_is_the_runs_tip_columns_at_every_scale(case1):
    """The payload drawn for a case-1 run is the run's tip_x/y/z (the model's tip, written by the run), and at
    scale s it is the rigid tip plus s times the deflection."""
    g = case1
    assert g.case == 1 and g.n1 == 2 and g.q.shape[1] == 3 + 2 * 2 + 2 * 2
    tip = _columns(g.result, ("tip_x", "tip_y", "tip_z"))
    rigid = _columns(g.result, ("tip_rigid_x", "tip_rigid_y", "tip_rigid_z"))
    assert np.abs(tip - rigid).max() > 1e-4  # the run bends
    for k in (3, len(g.t) // 2, len(g.t) - 1):
        for scale in (1.0, 20.0):
            np.testing.assert_allclose(g.parts(g.q[k], scale)["tip"], rigid[k] + scale * (tip[k] - rigid[k]),
                                       rtol=0, atol=1e-12)
    np.testing.assert_allclose(g.tip_path(), tip, rtol=0, atol=1e-12)
    np.testing.assert_allclose(g.peak_tip_deflection(), np.hypot(g.result.data["tip_V"], g.result.data["tip_W"]).max())


def test_case1_beam1_is_drawn_bent_and_beam2_leaves_its_deflected_end_with_its_slope(case1):
    from flexarm.models.case1.kinematics import beam1_end

    g = case1
    k = len(g.t) - 1
    q = g.q[k]
    parts = g.parts(q, 1.0)
    V1, W1, S1, T1 = beam1_end(q, g.n1, g.n, g.L1)
    assert math.hypot(V1, W1) > 1e-6  # beam 1's own deflection is in the run
    frame = kinematics.body_frame(q[1], q[2])
    end = parts["beam1"][-1]
    np.testing.assert_allclose(end, g.L1 * frame[0] + V1 * frame[1] + W1 * frame[2], atol=1e-14)
    np.testing.assert_allclose(parts["beam2"][0], end, atol=1e-14)  # beam 2's root on beam 1's deflected end
    # the slope is continuous at beam 1's end: one-sided difference quotients of the drawn deflection
    h = 1e-6
    V_left, V_at, V_right = g.deflection_along(q, [g.L1 - h, g.L1, g.L1 + h])[0]
    assert (V_at - V_left) / h == pytest.approx(S1, rel=1e-3)
    assert (V_right - V_at) / h == pytest.approx(S1, rel=1e-3)
    # beam 1 is a curve: its middle is off the chord from the pivot to its end (deflection ∝ z², z³)
    mid = parts["beam1"][len(parts["beam1"]) // 2]
    assert np.linalg.norm(mid - 0.5 * end) > 0.05 * math.hypot(V1, W1)
    # the inside part bends with beam 1 over the overlap and is straight behind the pivot
    inside = parts["inside"]
    assert inside[-1] == pytest.approx(end, abs=1e-14)
    assert (g.L1 - (g.L2 - q[0])) < 0 and inside[1] == pytest.approx(np.zeros(3), abs=1e-14)


def test_case1_run_animates_to_a_gif_with_the_payload_where_the_data_say(viewer_runs, case1, tmp_path):
    from PIL import Image

    out = tmp_path / "case1.gif"
    info = animate(viewer_runs["case1"], out, fps=1, speed=0.01, size=SMALL, progress=False)  # 0.03 s: 4 frames
    assert info.frames == 4 and out.exists()
    with Image.open(out) as gif:
        assert gif.n_frames == 4
    anim = ArmAnimator(case1, 20.0, SMALL)
    assert anim.beam1.get_label() == "beam 1 (deflected)"
    k = len(case1.t) - 1
    image = anim.frame(case1.t[k])
    res = case1.result
    tip = _columns(res, ("tip_x", "tip_y", "tip_z"))[k]
    rigid = _columns(res, ("tip_rigid_x", "tip_rigid_y", "tip_rigid_z"))[k]
    where = anim.project(rigid + 20.0 * (tip - rigid))[0]
    centre = _blob_centre(_payload_pixels(image), where)
    assert math.hypot(centre[0] - where[0], centre[1] - where[1]) <= 2.0


# --------------------------------------------------------------------------- goal and moving reference
def test_goal_is_the_references_final_value_and_the_moving_reference_tip_follows_the_profile(viewer_runs):
    """A trapezoid reference (a_max = 4, v_max = 1 on every axis, from r = 1, θ = φ = 0 to 2, 0.5, 0.5): the
    goal marker is the rigid tip at the final value (the plant's tip_goal in run.json); the moving marker at
    t = 0.25 s, the end of the acceleration phase, is at r = 1.125 m, θ = φ = 0.125 rad (½ a t²)."""
    g = ArmGeometry.from_run(viewer_runs["trapezoid"])
    assert g.reference_moves()
    np.testing.assert_allclose(g.goal_position(), g.result.metadata["tip_goal"], atol=1e-12)
    np.testing.assert_allclose(g.reference_tip_path([g.reference.end_time])[0], g.goal_position(), atol=1e-12)
    frame = kinematics.body_frame(0.125, 0.125)
    np.testing.assert_allclose(g.reference_tip_path([0.25])[0], (g.L1 + 1.125) * frame[0], atol=1e-12)
    np.testing.assert_allclose(g.reference_tip_path([0.0])[0], [g.L1 + 1.0, 0, 0], atol=1e-12)
    anim = ArmAnimator(g, None, SMALL)
    anim.draw(0.25)
    x, y, z = anim.reference.get_data_3d()
    np.testing.assert_allclose(np.ravel([x, z, -y]), (g.L1 + 1.125) * frame[0], atol=1e-12)
    x, y, z = anim.reference_line.get_data_3d()  # the whole planned path, start to goal, though the run is shorter
    assert g.t[-1] < g.reference.end_time
    np.testing.assert_allclose([x[0], z[0], -y[0]], [g.L1 + 1.0, 0, 0], atol=1e-12)
    np.testing.assert_allclose([x[-1], z[-1], -y[-1]], g.goal_position(), atol=1e-12)
    step = ArmAnimator(ArmGeometry.from_run(viewer_runs["case1"]), None, SMALL)
    assert step.reference is None and step.reference_line is None  # a step: the goal star says it all


def test_a_shaped_reference_is_rebuilt_from_the_shapers_the_run_recorded(viewer_runs):
    from flexarm.references.shaping import zv_shaper
    from flexarm.results import load_run

    result = load_run(viewer_runs["trapezoid"])
    shapers = [zv_shaper(20.0), zv_shaper(30.0, 0.1), zv_shaper(40.0)]
    result.metadata["config"]["shaper"]["type"] = "zv"
    result.metadata["controller"]["reference"] = {"type": "shaped", "shapers": [s.to_dict() for s in shapers]}
    g = ArmGeometry.from_result(result)
    assert type(g.reference).__name__ == "ShapedReference" and g.reference_moves()
    for t in (0.1, 0.3, 0.6):
        ref = g.reference.unshaped_sum(t)  # Σ A_i ref(t − t_i), the definition
        frame = kinematics.body_frame(ref[1], ref[2])
        np.testing.assert_allclose(g.reference_tip_path([t])[0], (g.L1 + ref[0]) * frame[0], atol=1e-12)
    np.testing.assert_allclose(g.reference_tip_path([g.reference.end_time])[0], g.goal_position(), atol=1e-12)


def test_a_video_into_the_run_folder_is_refused_while_a_run_writes_that_folder(short_runs, tmp_path, capsys):
    import shutil
    import subprocess
    import sys

    run = tmp_path / "base"
    shutil.copytree(short_runs["base"], run)
    holder = subprocess.Popen([sys.executable, "-c", "import sys, time; from flexarm import fileio\n"
                               "with fileio.folder_lock(sys.argv[1]):\n    print('held', flush=True); time.sleep(60)",
                               str(run)], stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "held"
        assert main(["animate", str(run), "--out", str(run / "a.gif"), "--fps", "4", "--quiet"]) == 2
        err = capsys.readouterr().err
        assert "being written by another flexarm process" in err and "Traceback" not in err
        assert not (run / "a.gif").exists()
        # a video written elsewhere does not need the run folder's lock
        assert main(["animate", str(run), "--out", str(tmp_path / "b.gif"), "--fps", "4", "--quiet"]) == 0
    finally:
        holder.kill()
        holder.wait()
    assert main(["animate", str(run), "--out", str(run / "a.gif"), "--fps", "4", "--quiet"]) == 0
    assert (run / "a.gif").exists() and not list(tmp_path.glob(".base.lock*"))
