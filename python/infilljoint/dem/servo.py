"""Gains of the normal-stress servo of the upper plate (CNL, CNS and the
settling of the virgin state).

The plate is moved kinematically: v_y = -(k_p e + I), I_{n+1} = I_n + k_i e_n,
e = sigma_target - sigma (dem/leg_shear.in). Two stiffnesses matter:

* the contact layer between plate and gouge, K_w = K k_n / d^2 per area: a
  plate step dy changes sigma by K_w dy at once; k_p dt K_w must stay below
  about 2 (stability of the step-by-step correction). The preparation servo
  sets k_p = alpha / (dt K_w) (`servo_alpha`) and k_i = k_p / N_i.
* the gouge itself, a layer of thickness H with the constrained modulus
  M = H dsigma/du: 200-1000 times softer than K_w. Its quasi-static response
  to the plate comes only after a wave has crossed it (time H/c,
  c = sqrt(M/rho_b)). With the preparation gains the loop seen by the gouge
  is an integral controller on a spring: a lightly damped oscillation (period
  about 6400 steps at 1 MPa and 1900 steps at 20 MPa in the pre-fix data/dem_unfiltered,
  damping ratio about 0.1-0.25), which every slip or compaction event
  excites.

The shear legs therefore use gains from the gouge (`loading_gains`): a
proportional gain that is a fraction `servo_load_kpz` of the impedance of
the gouge, k_p = kpz / Z with Z = sqrt(rho_b M) (kpz = 1: the plate absorbs the
stress waves it meets instead of reflecting them, and the quasi-static
error decays in one crossing time H/c), capped by the contact-layer bound
k_p dt K_w <= `servo_load_alpha_max`; and an integral time of
`servo_load_ti` crossing times, several times the proportional time constant,
so that the loop is damped. M is the tangent of the virgin CTD at the leg's
sigma0 (the sheared sample can be softer: the gain is then below the matched
one, which is the safe side).

With `servo_load_filter` = N_f > 0 the proportional term acts on the error
low-pass filtered over N_f steps (dem/servo_filter.in): the filter divides the
step-to-step gain of the contact layer by about N_f, so the cap becomes
alpha_max N_f and kpz can be tens (30 on the smoke samples, docs/dem.md)."""

from __future__ import annotations

import math

import numpy as np

from ..outputs import Refusal


def contact_layer_stiffness(cfg, dv) -> float:
    """K_w (Pa/m): contacts per plate area 1/d^2 times the unloading stiffness K k_n."""
    return cfg.K_unload * dv["kn_mean"] / dv["d_mean"] ** 2


def preparation_gains(cfg, dv) -> dict:
    """The servo of the virgin-state settling (a sample setting: `servo_alpha`, `servo_ni`)."""
    kw = contact_layer_stiffness(cfg, dv)
    kp = cfg.servo_alpha / (dv["dt"] * kw)
    return {"kp": kp, "ki": kp / cfg.servo_ni, "K_wall_est_Pa_per_m": kw}


def ctd_tangent(u, sigma, sigma0) -> float:
    """dsigma/du (Pa/m) of a loading curve at sigma0: a line through the rows
    with sigma in [sigma0/1.5, 1.5 sigma0] (at least four rows: the window
    widens until it has them)."""
    u, sigma = np.asarray(u, float), np.asarray(sigma, float)
    for f in (1.5, 2.0, 3.0, 5.0):
        sel = (sigma >= sigma0 / f) & (sigma <= sigma0 * f)
        if sel.sum() >= 4:
            k = float(np.polyfit(u[sel], sigma[sel], 1)[0])
            if k > 0:
                return k
    raise Refusal(f"servo: the virgin CTD has no rising part around sigma0 = {sigma0 / 1e6:g} MPa "
                  "to estimate the gouge stiffness from")


def loading_gains(cfg, dv, H: float, solid_fraction: float | None, ctd_u, ctd_sigma, sigma0: float) -> dict:
    """Servo gains of a shear leg from sigma0 (Pa), from the gouge's stiffness
    at sigma0 on the virgin CTD (`ctd_u`, `ctd_sigma` in DEM metres and Pa);
    the preparation gains if `servo_load_kpz` is 0."""
    cfg.check()
    if cfg.servo_load_kpz == 0:
        return dict(preparation_gains(cfg, dv), rule="preparation gains (servo_load_kpz = 0)")
    if solid_fraction is None or not 0 < solid_fraction < 1:
        raise Refusal(f"servo: the gouge's solid fraction must lie in (0, 1), got {solid_fraction!r}")
    rho_b = cfg.density * solid_fraction
    M = H * ctd_tangent(ctd_u, ctd_sigma, sigma0)
    Z = math.sqrt(rho_b * M)
    c = math.sqrt(M / rho_b)
    kw = contact_layer_stiffness(cfg, dv)
    # a filter of M steps (servo_load_filter) divides the step-to-step gain by about M
    kp = min(cfg.servo_load_kpz / Z, cfg.servo_load_alpha_max * max(cfg.servo_load_filter, 1.0) / (dv["dt"] * kw))
    t_cross = H / c
    ti_steps = cfg.servo_load_ti * t_cross / dv["dt"]
    return {"kp": kp, "ki": kp / ti_steps, "modulus_M_Pa": M, "impedance_Z_Pa_s_per_m": Z,
            "wave_speed_m_per_s": c, "crossing_time_steps": t_cross / dv["dt"],
            "integral_time_steps": ti_steps, "kp_times_Z": kp * Z,
            "alpha_contact_layer": kp * dv["dt"] * kw, "K_wall_est_Pa_per_m": kw,
            "filter_steps": cfg.servo_load_filter,
            "rule": "impedance of the gouge (servo_load_kpz / Z), capped by servo_load_alpha_max"
                    + (" x servo_load_filter; proportional term on the filtered error" if cfg.servo_load_filter else "")}
