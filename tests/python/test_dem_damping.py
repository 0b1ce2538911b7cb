"""The opt-in non-viscous damping of the DEM deck (Config.damping_nonviscous,
dem/damping.in): the branch drivers carry it, it is a loading field, and with
D = 0 the drivers and the deck digest are those of the deck without it, so
earlier runs resume unchanged. Stand-in for LIGGGHTS, no LIGGGHTS needed."""

from __future__ import annotations

import shutil

import pytest

from infilljoint.dem import config, plan
from infilljoint.dem.liggghts import deck_digest, deck_dir
from infilljoint.outputs import Refusal
from test_dem_runner import _branches_run, _run, fake  # noqa: F401  (the stand-in fixture)

H = 0.02
COMMON = {"props_file": "p", "fric_file": "f", "dem_dir": "d", "dt": 1e-7, "skin": 1e-4,
          "thermo_every": 1, "xc0": 0.0, "yc0": 0.0}


def _drivers(cfg):
    dv = config.derived(cfg)
    branches, _ = plan.build_plan(cfg, dv, H, only=None)
    gains = {"kp": 1e-6, "ki": 1e-9}
    return {b.name: plan.branch_driver_text(cfg, b, COMMON, gains) for b in branches}


def test_drivers_carry_the_damping_after_the_branch_setup():
    cfg = config.Config(damping_nonviscous=0.2)
    t_plate = config.derived(cfg)["t_plate"]
    for name, txt in _drivers(cfg).items():
        head, _, legs = txt.partition("include ${dem_dir}/damping.in\n")
        assert legs, name
        # after branch.in (its groups and measurements), before the first leg
        assert "include ${dem_dir}/branch.in" in head and "leg_" not in head, name
        assert "variable damp_D equal 0.2\n" in head and "variable damp_affine equal 1\n" in head
        assert f"variable t_plate equal {t_plate:.12g}\n" in head
        assert txt.count("damping.in") == 1
    cfg.damping_frame = "absolute"
    assert all("variable damp_affine equal 0\n" in t for t in _drivers(cfg).values())


def test_zero_damping_leaves_the_drivers_and_the_sample_unchanged():
    plain = _drivers(config.Config())
    assert not any("damp" in t for t in plain.values())
    for D in (0.0, 0):
        assert _drivers(config.Config(damping_nonviscous=D)) == plain
    # the same damping set per run, not per sample: --resume keeps the prepared sample
    for f in ("damping_nonviscous", "damping_frame"):
        assert f not in config.SAMPLE_FIELDS


def test_bad_damping_settings_are_refused_by_name():
    for bad in ({"damping_nonviscous": 1.0}, {"damping_nonviscous": -0.1},
                {"damping_nonviscous": float("nan")}, {"damping_frame": "plates"}):
        with pytest.raises(Refusal, match="damping_nonviscous, damping_frame"):
            config.Config(**bad).check()
    c = config.Config()
    c.set_field("damping_nonviscous=0.2")
    c.set_field("damping_frame=absolute")
    assert (c.damping_nonviscous, c.damping_frame) == (0.2, "absolute")
    c.check()


def test_the_optional_deck_file_is_not_in_the_deck_digest(tmp_path):
    deck = tmp_path / "dem"
    shutil.copytree(deck_dir(), deck)
    before = deck_digest(deck)
    (deck / "damping.in").unlink()
    assert deck_digest(deck) == before          # the deck before damping.in existed: same digest
    assert deck_digest(deck_dir(), ("damping.in",)) != before


def test_resume_with_damping_reruns_the_branches_not_the_sample(fake, tmp_path):  # noqa: F811
    """D = 0 -> 0.2 on --resume: every branch (the virgin CTD too) runs again
    from the kept sample, its drivers carry the damping file's digest; an edit
    of damping.in re-runs the damped branches only."""
    out = tmp_path / "out"
    decks = tmp_path / "checkout" / "dem"
    shutil.copytree(deck_dir(), decks)
    mp = pytest.MonkeyPatch()
    mp.setenv("INFILLJOINT_DEM_DECK", str(decks))
    try:
        assert _run(["--keep-work"], out) == 0
        n = len(_branches_run(fake))
        fake.unlink()
        with (decks / "damping.in").open("a") as f:
            f.write("# an edit\n")
        assert _run(["--resume", "--keep-work"], out) == 0
        assert _branches_run(fake) == []                         # undamped branches kept
        fake.unlink()
        assert _run(["--resume", "--keep-work", "--set", "damping_nonviscous=0.2"], out) == 0
        assert len(_branches_run(fake)) == n and "prepare_driver.in" not in fake.read_text()
        digest = deck_digest(decks, ("damping.in",))
        for drv in (out / "work").glob("br_*.in"):
            assert f"variable damping_digest string {digest}\n" in drv.read_text()
        fake.unlink()
        assert _run(["--resume", "--keep-work", "--set", "damping_nonviscous=0.2"], out) == 0
        assert _branches_run(fake) == []
        fake.unlink()
        with (decks / "damping.in").open("a") as f:
            f.write("# another edit\n")
        assert _run(["--resume", "--keep-work", "--set", "damping_nonviscous=0.2"], out) == 0
        assert len(_branches_run(fake)) == n
    finally:
        mp.undo()


@pytest.mark.usefixtures("fake")
def test_partial_rerun_refuses_damping_on_a_run_that_did_not_record_it(tmp_path, capsys):
    """A run made before the damping existed has no damping fields in its
    metadata: it ran undamped, so `--resume --only` with D > 0 (which would mix
    damped and undamped legs) is refused; with D = 0 it goes on."""
    import json

    out = tmp_path / "out"
    assert _run([], out) == 0
    meta = json.loads((out / "metadata.json").read_text())
    for k in ("damping_nonviscous", "damping_frame"):
        del meta["config"][k]
    (out / "metadata.json").write_text(json.dumps(meta))
    capsys.readouterr()
    assert _run(["--resume", "--only", "cnl_sigma01", "--set", "damping_nonviscous=0.2"], out) == 2
    err = capsys.readouterr().err
    assert "damping_nonviscous" in err and "not recorded" in err
    assert _run(["--resume", "--only", "cnl_sigma01"], out) == 0
