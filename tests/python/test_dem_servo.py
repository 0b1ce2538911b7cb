"""Servo gains of the shear legs (infilljoint.dem.servo) and the rest-phase
report on averaged samples; no LIGGGHTS needed."""

from __future__ import annotations

import importlib
import math
from pathlib import Path

import numpy as np
import pytest

from test_dem_smoke import dem  # noqa: F401  (imports infilljoint.dem without the core)

config = importlib.import_module("infilljoint.dem.config")
plan = importlib.import_module("infilljoint.dem.plan")
servo = importlib.import_module("infilljoint.dem.servo")
report = importlib.import_module("infilljoint.dem.report")
outputs = importlib.import_module("infilljoint.outputs")

H = 0.02                 # m, gouge thickness
PHI = 0.58               # solid fraction


def _ctd(n=400):
    """A convex loading curve sigma = a u^2 (DEM metres, Pa): tangent 2 a u (a gouge
    stiff enough for the gain at 1 MPa to stay below the contact-layer cap)."""
    u = np.linspace(0.0, 1e-3, n)
    return u, 1e14 * u ** 2


def test_tangent_of_the_virgin_ctd_is_the_local_slope():
    u = np.linspace(0.0, 1e-3, 200)
    assert servo.ctd_tangent(u, 3e10 * u, 5e6) == pytest.approx(3e10, rel=1e-9)
    u, s = _ctd()
    # a line over sigma0/1.5 .. 1.5 sigma0 of a parabola: the slope of its chord
    s0 = 5e6
    lo, hi = math.sqrt(s0 / 1.5 / 1e14), math.sqrt(1.5 * s0 / 1e14)
    assert servo.ctd_tangent(u, s, s0) == pytest.approx(1e14 * (lo + hi), rel=0.02)
    with pytest.raises(outputs.Refusal, match="no rising part"):
        servo.ctd_tangent(u, 1e7 - 1e10 * u, 5e6)        # an unloading curve
    with pytest.raises(outputs.Refusal, match="20 MPa"):
        servo.ctd_tangent(u, 0 * u + 1e6, 20e6)           # never reaches sigma0 / 5


def test_loading_gain_is_the_impedance_fraction_with_its_damping_time():
    cfg = config.Config(servo_load_kpz=1.0, servo_load_filter=0.0)   # the loose tuned sample's setting
    dv = config.derived(cfg)
    u, s = _ctd()
    g = servo.loading_gains(cfg, dv, H, PHI, u, s, 1e6)
    M = H * servo.ctd_tangent(u, s, 1e6)
    rho_b = cfg.density * PHI
    assert g["modulus_M_Pa"] == pytest.approx(M, rel=1e-12)
    assert g["kp"] == pytest.approx(cfg.servo_load_kpz / math.sqrt(rho_b * M), rel=1e-12)
    assert g["kp_times_Z"] == pytest.approx(cfg.servo_load_kpz, rel=1e-12)
    assert g["alpha_contact_layer"] < cfg.servo_load_alpha_max     # not capped here
    # integral time: servo_load_ti crossing times H/c, in steps; ki per step
    c = math.sqrt(M / rho_b)
    assert g["integral_time_steps"] == pytest.approx(cfg.servo_load_ti * H / c / dv["dt"], rel=1e-12)
    assert g["ki"] == pytest.approx(g["kp"] / g["integral_time_steps"], rel=1e-12)
    # a softer gouge (lower stress here) gets the larger gain
    g5 = servo.loading_gains(cfg, dv, H, PHI, u, s, 5e6)
    assert g5["kp"] < g["kp"]


def test_loading_gain_capped_by_the_contact_layer_and_zero_is_the_old_servo():
    cfg = config.Config(servo_load_kpz=1e6, servo_load_filter=0.0)   # far above the (unfiltered) cap
    dv = config.derived(cfg)
    u, s = _ctd()
    g = servo.loading_gains(cfg, dv, H, PHI, u, s, 1e6)
    assert g["alpha_contact_layer"] == pytest.approx(cfg.servo_load_alpha_max, rel=1e-12)
    old = servo.loading_gains(config.Config(servo_load_kpz=0.0, servo_load_filter=0.0), dv, H, PHI, u, s, 1e6)
    prep = servo.preparation_gains(config.Config(), dv)
    assert (old["kp"], old["ki"]) == (prep["kp"], prep["ki"])
    assert prep["kp"] * dv["dt"] * prep["K_wall_est_Pa_per_m"] == pytest.approx(config.Config().servo_alpha)
    for bad in ({"servo_load_ti": -1.0}, {"servo_load_kpz": -1.0}, {"servo_load_alpha_max": 0.0}):
        with pytest.raises(outputs.Refusal, match="servo_load_kpz"):
            config.Config(**bad).check()
        with pytest.raises(outputs.Refusal, match="servo_load_kpz"):
            servo.loading_gains(config.Config(**dict({"servo_load_kpz": 1.0}, **bad)), dv, H, PHI, u, s, 1e6)


def test_shear_legs_get_their_own_gains_and_the_sample_does_not_depend_on_them():
    cfg = config.Config(rest_load_held=False)
    dv = config.derived(cfg)
    seen = []

    def gains(sig0):
        seen.append(sig0)
        return {"kp": 1e-6 * 1e6 / sig0, "ki": 1e-9}

    branches, _ = plan.build_plan(cfg, dv, H, only="rest", gains=gains)
    common = {"props_file": "p", "fric_file": "f", "dem_dir": "d", "dt": dv["dt"], "skin": 1e-4,
              "thermo_every": 1, "xc0": 0.0, "yc0": 0.0}
    prep = servo.preparation_gains(cfg, dv)
    by = {b.name: b for b in branches}
    txt = plan.branch_driver_text(cfg, by["cnl_sigma01"], common, prep)
    assert "variable kp equal 1e-06" in txt and f"variable ki equal {1e-9:.12g}" in txt
    assert "variable kp equal 2e-07" in plan.branch_driver_text(cfg, by["cns_sigma05_K20"], common, prep)
    # CND and CTD legs keep the preparation gains (their servo is off)
    assert f"variable kp equal {prep['kp']:.12g}" in plan.branch_driver_text(cfg, by["cnd_sigma05"], common, prep)
    assert "variable rest_file string rest_cnl_sigma01_0.txt" in txt
    assert "variable rest_load equal 0" in txt           # the plate is held
    cfg.rest_load_held = True
    assert "variable rest_load equal 1" in plan.branch_driver_text(cfg, by["cnl_sigma01"], common, prep)
    assert set(seen) >= {1e6, 5e6, 10e6, 20e6}
    for f in ("servo_load_kpz", "servo_load_ti", "servo_load_alpha_max"):
        assert f not in config.SAMPLE_FIELDS


def _raw(path, rows, start=None, end=None):
    with Path(path).open("w") as f:
        if start:
            f.write(" ".join(map(str, start)) + "\n")
        for r in rows:
            f.write(" ".join(map(str, r)) + "\n")
        if end:
            f.write(" ".join(map(str, end)) + "\n")


def test_rest_relaxation_is_read_on_block_means(tmp_path):
    """The leg ends at a mean sigma of 5 MPa with an instantaneous spike; the
    rest relaxes to 4.6 MPa within its first half and then stays: 8 % on the
    block means, 0 % over the second half."""
    leg = [(1e-3, 0.0, 3e6, 5e6, 5e6)] * 40
    _raw(tmp_path / "raw_cnl_sigma05_0.txt", leg, start=(0, 0, 0, 5e6), end=(1e-3, 0, 3e6, 5.5e6))
    rest = [(1e-3, 0.0, 2.8e6, 5e6 - 0.4e6 * min(k / 20, 1.0), 0.0) for k in range(80)]
    _raw(tmp_path / "rest_cnl_sigma05_0.txt", rest)
    (tmp_path / "br_cnl_sigma05.screen").write_text(
        "REST0 cnl_sigma05:0 tau=3e6 sig=5.5e6\nREST1 cnl_sigma05:0 tau=2.8e6 sig=4.6e6\n")
    r = report.rest_report(tmp_path)["cnl_sigma05"]
    assert r["dsigma_over_sigma"] == pytest.approx(-0.08, abs=1e-12)
    assert r["dtau_over_sigma"] == pytest.approx(-0.04, abs=1e-12)
    assert r["dsigma_over_sigma_second_half"] == pytest.approx(0.0, abs=1e-12)
    assert r["dsigma_over_sigma_instant"] == pytest.approx(-0.9 / 5.5, abs=1e-12)
    assert r["rest_blocks"] == 8
    assert r["du_dem_mm"] == pytest.approx(0.0, abs=1e-15)       # the plate was held
    # an older run without rest samples: the instantaneous change only
    (tmp_path / "rest_cnl_sigma05_0.txt").unlink()
    r = report.rest_report(tmp_path)["cnl_sigma05"]
    assert r["dsigma_over_sigma"] == pytest.approx(-0.9 / 5.5, abs=1e-12)


def test_dem_check_shows_the_rest_drop_and_what_still_changes(tmp_path):
    from test_dem_figures import _folder
    import json
    figures = importlib.import_module("infilljoint.dem.figures")
    d = _folder(tmp_path)
    rest = {"cnl_sigma05": {"dtau_over_sigma": -0.07, "dsigma_over_sigma": -0.115,
                            "dtau_over_sigma_second_half": -0.0007, "dsigma_over_sigma_second_half": 0.003},
            "cnd_sigma05": {"dtau_over_sigma": -0.3, "dsigma_over_sigma": -0.3,
                            "dtau_over_sigma_second_half": -0.3, "dsigma_over_sigma_second_half": 0.3}}
    (d / "metadata.json").write_text(json.dumps({"quasi_static": {
        "rest": rest, "servo_tracking": {"cnl_sigma05": {"rms_rel_error": 0.009}},
        "rate_halving": {"max_dtau_over_sigma0": 0.01}}}))
    fig = figures.macro_figures(d)
    assert fig["rest_relaxation_max"] == pytest.approx(0.115)      # CNL legs only
    assert fig["rest_second_half_max"] == pytest.approx(0.003)
    assert "second half" in figures.table(fig) and "0.30" in figures.table(fig)
