"""The parts on their own (python/bind_parts.cc) against the CLI and against their definitions
(docs: /work/shared/spec/method.md 1-4): a Renderer's image equals `pulsevs render`'s PNG bit
for bit; the estimate of a rendered image recovers its pose within what its covariance allows;
pose()/t_thetau() against Rodrigues and a quarter turn; DecoupledPbvs against eq. 11-12; gain
tuning against `pulsevs run`'s summary.json; the schedules against their on-times; bad input is
a ValueError with the CLI's one-line message."""
import json
import math
import os
import subprocess

import numpy as np
import pytest

import pulsevs

SRC = os.environ.get("PULSEVS_SOURCE_DIR", os.path.dirname(os.path.dirname(os.path.dirname(
    os.path.abspath(__file__)))))
BIN = os.environ.get("PULSEVS_BINARY", os.path.join(SRC, "build", "bin", "pulsevs"))
# chi-square with 6 degrees of freedom: the 99.9 % quantile.
CHI2_6_999 = 22.458


def cli(*args):
    return subprocess.run([BIN, *args], capture_output=True, text=True)


def cli_error(*args):
    r = cli(*args)
    assert r.returncode == 2, r.stderr
    prefix = "pulsevs: error: "
    assert r.stderr.startswith(prefix), r.stderr
    return r.stderr.strip()[len(prefix):]


def rodrigues(thetau):
    """R = I + sin(th) [u]x + (1 - cos(th)) [u]x^2, written out here, independently of C++."""
    th = np.linalg.norm(thetau)
    if th == 0:
        return np.eye(3)
    u = np.asarray(thetau) / th
    K = np.array([[0, -u[2], u[1]], [u[2], 0, -u[0]], [-u[1], u[0], 0]])
    return np.eye(3) + math.sin(th) * K + (1 - math.cos(th)) * K @ K


def pose_error(X_est, X_true):
    """(dp, dtheta) in the estimator's parametrisation: p = p_est + dp, R = exp([dth]x) R_est."""
    dp = X_true[:3, 3] - X_est[:3, 3]
    R = np.eye(4)
    R[:3, :3] = X_true[:3, :3] @ X_est[:3, :3].T
    return np.concatenate([dp, pulsevs.t_thetau(R)[1]])


# --- poses ---

def test_pose_is_rodrigues_and_round_trips():
    rng = np.random.default_rng(4)
    for _ in range(50):
        t = rng.normal(size=3)
        axis = rng.normal(size=3)
        thetau = axis / np.linalg.norm(axis) * rng.uniform(1e-3, 3.0)
        X = pulsevs.pose(t, thetau)
        assert X.shape == (4, 4) and X.dtype == np.float64
        np.testing.assert_allclose(X[:3, :3], rodrigues(thetau), rtol=0, atol=1e-15)
        np.testing.assert_array_equal(X[:3, 3], t)
        np.testing.assert_array_equal(X[3], [0, 0, 0, 1])
        t2, thetau2 = pulsevs.t_thetau(X)
        np.testing.assert_array_equal(t2, t)
        np.testing.assert_allclose(thetau2, thetau, rtol=0, atol=1e-12)
        # the pair is accepted wherever a pose is
        np.testing.assert_array_equal(pulsevs.t_thetau((t, thetau))[1], thetau2)


def test_quarter_turn_about_z_and_the_half_turn_convention():
    X = pulsevs.pose([1, 2, 3], [0, 0, math.pi / 2])
    np.testing.assert_allclose(X[:3, :3], [[0, -1, 0], [1, 0, 0], [0, 0, 1]], atol=2.3e-16)  # 1 ulp
    # p_A = X_AB p_B: the x axis of B is the y axis of A
    np.testing.assert_allclose(X @ [1, 0, 0, 1], [1, 3, 3, 1], atol=1e-15)
    Rz = np.eye(4)
    Rz[:3, :3] = [[0, -1, 0], [1, 0, 0], [0, 0, 1]]
    np.testing.assert_allclose(pulsevs.t_thetau(Rz)[1], [0, 0, math.pi / 2], atol=1e-16)
    # at theta = pi the axis's largest component is positive (core/pose.h)
    half = np.diag([-1.0, -1.0, 1.0, 1.0])
    np.testing.assert_allclose(pulsevs.t_thetau(half)[1], [0, 0, math.pi], atol=1e-15)
    np.testing.assert_allclose(pulsevs.t_thetau(pulsevs.pose([0, 0, 0], [0, 0, -math.pi]))[1],
                               [0, 0, math.pi], atol=1e-15)


def test_bad_poses_are_value_errors():
    with pytest.raises(ValueError, match=r"X: expected a 4x4 array or a pair \(t, thetau\), got "
                                         r"shape \(3, 3\)"):
        pulsevs.t_thetau(np.eye(3))
    with pytest.raises(ValueError, match=r"X: Pose: rotation is not a finite rotation matrix"):
        pulsevs.t_thetau(np.diag([1.0, 1.0, 2.0, 1.0]))
    with pytest.raises(ValueError, match=r"X: Pose: rotation"):
        pulsevs.t_thetau(np.diag([1.0, 1.0, -1.0, 1.0]))  # a reflection
    with pytest.raises(ValueError, match=r"X: expected the last row \(0, 0, 0, 1\)"):
        pulsevs.t_thetau(np.diag([1.0, 1.0, 1.0, 2.0]))
    with pytest.raises(ValueError, match=r"thetau: expected an array of shape \(3,\), got shape "
                                         r"\(2,\)"):
        pulsevs.pose([0, 0, 0], [0, 0])
    with pytest.raises(ValueError, match="pose: "):
        pulsevs.pose([0, 0, 0], [0, 0, 1e9])
    with pytest.raises(pulsevs.InputError):
        pulsevs.DecoupledPbvs().twist("not a pose")


# --- cameras, targets, errors as the CLI prints them ---

def test_camera_and_target_as_files_give_them():
    c = pulsevs.Camera("default-640x480")
    assert (c.width, c.height) == (640, 480)
    np.testing.assert_array_equal(c.K, [[800, 0, 319.5], [0, 800, 239.5], [0, 0, 1]])
    assert c.path.endswith("assets/cameras/default-640x480.yaml")
    assert pulsevs.Camera(c.path).K.tolist() == c.K.tolist()
    t = pulsevs.Target("paper-dots")
    assert t.name == "paper-dots"
    assert t.points.shape == (4, 3) and np.all(t.points[:, 2] == 0)
    np.testing.assert_array_equal(np.abs(t.points[:, :2]), 0.05)  # the paper's 0.1 m square


def test_bad_camera_and_target_raise_the_clis_message(tmp_path):
    # a camera name resolves as a scenario's vision.camera does
    scenario = tmp_path / "s.yaml"
    scenario.write_text("name: t\nvision: {camera: no-such-camera}\n")
    with pytest.raises(ValueError) as e:
        pulsevs.Camera("no-such-camera")
    assert str(e.value) == cli_error("run", str(scenario), "--out", str(tmp_path / "o"))
    # a path as `pulsevs render --camera` takes it
    bad = tmp_path / "cam.yaml"
    bad.write_text("image_width: 640\nimage_height: -3\n")
    with pytest.raises(ValueError) as e:
        pulsevs.Camera(str(bad))
    assert str(e.value) == cli_error("render", "--camera", str(bad), "--pose", "0,0,0.5,0,0,0",
                                     "--out", str(tmp_path / "x.png"))
    with pytest.raises(ValueError) as e:
        pulsevs.Target("no-such-target")
    assert str(e.value) == cli_error("render", "--target", "no-such-target", "--pose",
                                     "0,0,0.5,0,0,0", "--out", str(tmp_path / "x.png"))


def test_bad_renderer_options_raise_the_clis_message(tmp_path):
    with pytest.raises(ValueError) as e:
        pulsevs.Renderer(pulsevs.Camera(), pulsevs.Target(), background=300)
    assert str(e.value) == cli_error("render", "--background", "300", "--pose", "0,0,0.5,0,0,0",
                                     "--out", str(tmp_path / "x.png"))
    with pytest.raises(ValueError, match="shutter: expected global or rolling, got 'sideways'"):
        pulsevs.Renderer(pulsevs.Camera(), pulsevs.Target(), shutter="sideways")
    with pytest.raises(ValueError) as e:
        pulsevs.paper_case_X_CT(400, 10, 30)
    assert str(e.value) == cli_error("render", "--case", "400,10,30", "--out",
                                     str(tmp_path / "x.png"))


# --- the renderer ---

RENDER_CASES = [
    # (CLI arguments, Renderer keywords, X_CT, twist)
    (["--case", "10,10,30"], {}, ("case", (10, 10, 30)), None),
    (["--target", "checkerboard", "--pose", "0.01,-0.02,0.6,0.2,-0.1,0.3", "--noise", "4",
      "--seed", "7", "--blur", "0.8", "--background", "40"],
     {"noise": 4, "seed": 7, "blur": 0.8, "background": 40},
     ("pose", ([0.01, -0.02, 0.6], [0.2, -0.1, 0.3])), None),
    (["--case", "10,60,100", "--exposure-time", "0.008", "--twist", "0.05,0,0,0,0.3,0"],
     {"exposure_time": 0.008}, ("case", (10, 60, 100)), [0.05, 0, 0, 0, 0.3, 0]),
]


@pytest.mark.parametrize("args,kw,where,twist", RENDER_CASES)
def test_renderer_image_equals_pulsevs_render_png(tmp_path, args, kw, where, twist):
    out = tmp_path / "cli.png"
    r = cli("render", *args, "--out", str(out))
    assert r.returncode == 0, r.stderr
    target = args[args.index("--target") + 1] if "--target" in args else "paper-dots"
    X_CT = (pulsevs.paper_case_X_CT(*where[1]) if where[0] == "case"
            else pulsevs.pose(*where[1]))
    rend = pulsevs.Renderer(pulsevs.Camera(), pulsevs.Target(target), **kw)
    image = rend.render(X_CT, twist=twist)
    assert image.dtype == np.uint8 and image.shape == (480, 640)
    png = pulsevs.read_png(str(out))
    assert png.shape == image.shape
    assert np.array_equal(image, png)
    assert 0 < np.count_nonzero(image != image[0, 0])  # not a blank frame
    try:  # the same PNG through another decoder, where one is installed
        from PIL import Image
        assert np.array_equal(np.asarray(Image.open(out)), image)
    except ImportError:
        pass


def test_renderer_reuses_its_context_over_calls():
    cam, tgt = pulsevs.Camera(), pulsevs.Target()
    r = pulsevs.Renderer(cam, tgt)
    a = r.render(pulsevs.paper_case_X_CT(10, 10, 30))
    b = r.render(pulsevs.paper_case_X_CT(60, 10, 100))
    c = r.render(pulsevs.paper_case_X_CT(10, 10, 30))
    assert not np.array_equal(a, b)
    assert np.array_equal(a, c)
    assert r.camera.width == cam.width and r.target.name == tgt.name
    with pytest.raises(ValueError, match="X_CT: expected a 4x4 array"):
        r.render(np.eye(3))


# --- the estimator ---

def test_estimate_recovers_the_rendered_pose_within_its_covariance():
    cam, tgt = pulsevs.Camera(), pulsevs.Target()
    X_CT = pulsevs.paper_case_X_CT(10, 10, 30)
    # noise free: the disc edges are area-exact to 0.5 % (renderer.h), centres to ~0.01 px;
    # 2e-5 m is 0.03 px of image motion at 0.5 m and f = 800 px.
    image = pulsevs.Renderer(cam, tgt).render(X_CT)
    est = pulsevs.estimate(image, cam, tgt)
    assert est.ok and est.status == "ok" and est.num_points == 4
    X, cov = est
    assert X.shape == (4, 4) and cov.shape == (6, 6)
    np.testing.assert_allclose(cov, cov.T, rtol=0, atol=1e-9 * np.abs(cov).max())
    assert np.all(np.linalg.eigvalsh(cov) > 0)
    d = pose_error(X, X_CT)
    assert np.max(np.abs(d[:3])) < 2e-5
    assert d @ np.linalg.solve(cov, d) < CHI2_6_999
    # with pixel noise of 3 gray levels the errors grow and the covariance with them: each
    # frame's normalised error squared is a chi-square(6) draw (seeded, so the test is fixed)
    r = pulsevs.Renderer(cam, tgt, noise=3.0, seed=11)
    estimator = pulsevs.Estimator(tgt)
    nees = []
    for _ in range(16):
        X, cov = estimator.estimate(r.render(X_CT), cam)
        d = pose_error(X, X_CT)
        nees.append(d @ np.linalg.solve(cov, d))
    assert max(nees) < CHI2_6_999
    # the mean of 16 chi-square(6) draws: 6 +- 0.87 (one sigma); +-4 sigma
    assert 2.5 < np.mean(nees) < 9.5, nees


def test_estimate_failure_is_a_status_and_bad_images_are_value_errors():
    cam, tgt = pulsevs.Camera(), pulsevs.Target()
    est = pulsevs.estimate(np.zeros((480, 640), np.uint8), cam, tgt)
    assert not est.ok and est.status in ("lost", "too_few_features", "failed")
    X, cov = est
    assert X is None and not cov.any()
    with pytest.raises(ValueError, match=r"image: expected 480 x 640 pixels"):
        pulsevs.estimate(np.zeros((48, 64), np.uint8), cam, tgt)
    with pytest.raises(ValueError, match="image: expected dtype uint8, got float64"):
        pulsevs.estimate(np.zeros((480, 640)), cam, tgt)


# --- control ---

def test_decoupled_pbvs_is_eq_11_12():
    lv, lw = 0.75, 1.5
    law = pulsevs.DecoupledPbvs(lambda_v=lv, lambda_w=lw)
    # a quarter turn about z: R^T t = (t_y, -t_x, t_z)
    X = pulsevs.pose([0.1, 0.2, 0.3], [0, 0, math.pi / 2])
    np.testing.assert_allclose(law.twist(X), [-lv * 0.2, lv * 0.1, -lv * 0.3,
                                              0, 0, -lw * math.pi / 2], rtol=0, atol=1e-16)
    rng = np.random.default_rng(9)
    for _ in range(20):
        t, tu = rng.normal(size=3) * 0.1, rng.normal(size=3)
        X = pulsevs.pose(t, tu)
        v_hat, w_hat = pulsevs.DecoupledPbvs.unit_command(X)
        np.testing.assert_allclose(v_hat, -rodrigues(tu).T @ t, rtol=0, atol=1e-15)
        np.testing.assert_allclose(w_hat, -pulsevs.t_thetau(X)[1], rtol=0, atol=0)
        np.testing.assert_array_equal(law.twist(X), np.concatenate([lv * v_hat, lw * w_hat]))
        assert pulsevs.error_norms(X) == (np.linalg.norm(t), np.linalg.norm(
            pulsevs.t_thetau(X)[1]))
    with pytest.raises(ValueError, match="lambda_v: expected a finite gain >= 0"):
        pulsevs.DecoupledPbvs(lambda_v=-1)


TUNING_SCENARIOS = [
    # (scenario text, X_C*C0, tune_gains keywords)
    ("initial: {paper_case: [10, 60, 100]}\ndesired_depth_m: 0.6\n"
     "control: {lambda: 2.0, e_final: 5.0e-4, quantization: floor}\n"
     "time: {ts: 0.001, tbar: 0.04}\n",
     ("case", (10, 60, 100, 0.6)),
     {"lambda_": 2.0, "e_final": 5e-4, "ts": 0.001, "resolution": 40, "quantization": "floor"}),
    ("initial: {pose: [0.05, -0.02, 0.1, 0.3, -0.2, 0.4]}\n",
     ("pose", ([0.05, -0.02, 0.1], [0.3, -0.2, 0.4])), {}),
]


@pytest.mark.parametrize("text,initial,kw", TUNING_SCENARIOS)
def test_gain_tuning_equals_pulsevs_runs_summary(tmp_path, text, initial, kw):
    path = tmp_path / "s.yaml"
    path.write_text("name: t\nmodes: [gain]\n" + text)
    r = cli("run", str(path), "--out", str(tmp_path / "o"))
    assert r.returncode == 0, r.stderr
    with open(tmp_path / "o" / "summary.json", encoding="utf-8") as f:
        summary = json.load(f)
    X0 = (pulsevs.paper_initial_pose(*initial[1]) if initial[0] == "case"
          else pulsevs.pose(*initial[1]))
    g = pulsevs.tune_gains(*pulsevs.error_norms(X0), **kw)
    assert g.to_dict() == summary["tuning"]
    assert g.duty_v == g.pulses_v / kw.get("resolution", 20)
    assert (g.lambda_v, g.lambda_w) == (g.lambda_ * g.duty_v, g.lambda_ * g.duty_w)
    # the larger error norm's channel is never modulated (method.md 3)
    assert (g.duty_v if g.e_v0_m >= g.e_w0_rad else g.duty_w) == 1.0


def test_gain_tuning_equations():
    lam, ts, e_n = 1.0, 0.002, 1e-3
    g = pulsevs.tune_gains(0.1, 0.5, lambda_=lam, e_final=e_n, ts=ts)
    n_real = math.log(e_n / 0.5) / math.log(1 - lam * ts)  # eq. 15
    assert g.n_real == pytest.approx(n_real, rel=1e-14) and g.n_ticks == math.ceil(n_real)
    w = (1 - (e_n / 0.1) ** (1 / g.n_ticks)) / (lam * ts)  # eq. 16
    assert g.weight_v == pytest.approx(w, rel=1e-12) and g.weight_w == 1.0
    assert g.pulses_v == round(w * 20) and g.duty_w == 1.0
    with pytest.raises(ValueError, match="quantization: expected nearest, floor or ceil"):
        pulsevs.tune_gains(0.1, 0.5, quantization="up")


def on_time(schedule, periods=3, steps_per_tick=100):
    """The time the gain is on over `periods` periods, on a fine grid of midpoints."""
    dt = 0.002 / steps_per_tick
    t = (np.arange(round(periods * schedule.period / dt)) + 0.5) * dt
    return np.count_nonzero(schedule.gain_at(t)) * dt, t, schedule.gain_at(t)


@pytest.mark.parametrize("n", [1, 7, 15, 19])
def test_schedules_against_their_definitions(n):
    ts, M, lam = 0.002, 20, 2.0
    tbar = M * ts
    pwm = pulsevs.Schedule("pwm", n, amplitude=lam)
    np.testing.assert_array_equal(pwm.on_intervals, [[0.0, n * ts]])
    total, t, g = on_time(pwm)
    assert total == pytest.approx(3 * n * ts, abs=1e-9)  # duty -> on-time n Ts per period
    phase = t % tbar
    np.testing.assert_array_equal(g, np.where(phase < n * ts, lam, 0.0))
    pfm = pulsevs.Schedule("pfm", n, amplitude=lam)
    k = np.arange(n)
    np.testing.assert_allclose(pfm.on_intervals, np.c_[k * tbar / n, k * tbar / n + ts],
                               rtol=0, atol=1e-18)
    assert on_time(pfm)[0] == pytest.approx(3 * n * ts, abs=1e-9)
    grid = pulsevs.Schedule("pfm-grid", n, amplitude=lam)
    slots = (k * M) // n
    np.testing.assert_allclose(grid.on_intervals, np.c_[slots * ts, (slots + 1) * ts], atol=1e-18)
    gain = pulsevs.Schedule("gain", n, amplitude=lam)
    assert gain.on_gain == lam * n / M and gain.gain_at(0.0123) == lam * n / M
    for s in (pwm, pfm, grid, gain):
        assert s.duty == n / M and s.pulses == n and s.period == tbar
        assert s.mean_gain() == pytest.approx(lam * n / M, rel=1e-12)
    # the train repeats every period; a scalar gives a float
    assert pwm.gain_at(0.0) == lam and pwm.gain_at(tbar + 0.0005) == lam
    assert pwm.gain_at(tbar - 1e-6) == (lam if n == M else 0.0)


def test_full_duty_is_always_on_and_bad_schedules_are_value_errors():
    for mode in ("gain", "pwm", "pfm", "pfm-grid"):
        s = pulsevs.Schedule(mode, 20)
        np.testing.assert_array_equal(s.on_intervals, [[0.0, 0.04]])
        assert s.on_gain == 1.0
    with pytest.raises(ValueError, match="gain schedule: need amplitude > 0"):
        pulsevs.Schedule("pwm", 0)
    with pytest.raises(ValueError, match="mode: expected gain, pwm, pfm or pfm-grid, got 'am'"):
        pulsevs.Schedule("am", 3)
