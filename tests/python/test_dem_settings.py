"""Reproducible decks: `dem run`'s defaults are the committed deck's settings,
every data/ folder records its settings in settings.toml, which
`dem run --config` replays; a record that lacks a field added later reads
as the deck before it (LEGACY), not as today's default. Seconds, the
stand-in LIGGGHTS."""
from __future__ import annotations

import json
from dataclasses import asdict
from pathlib import Path

import pytest
from test_dem_runner import _run, fake  # noqa: F401  (the stand-in fixture)

from infilljoint.dem import main as dem_main
from infilljoint.dem.config import LEGACY, Config, derived, read_settings, settings_text
from infilljoint.dem.plan import branches_held, build_plan
from infilljoint.outputs import Refusal

ROOT = Path(__file__).resolve().parents[2]
ENSEMBLE = "infilljoint.dem ensemble"  # the generator an ensemble folder's metadata.json records
# the `dem run` folders of data/ (an ensemble folder holds its seeds' runs, checked below)
DATA = sorted(p.parent for p in (ROOT / "data").glob("*/metadata.json")
              if json.loads(p.read_text()).get("generator") != ENSEMBLE)


def _recorded(meta: dict) -> dict:
    return {k: (tuple(v) if isinstance(v, list) else v) for k, v in meta["config"].items()}


def test_the_defaults_are_the_committed_decks_settings():
    """Every field data/dem's metadata records equals the default: `dem run` with
    no --set runs the committed deck (the fields added after it, the reversal
    legs, are the only ones it lacks)."""
    meta = json.loads((ROOT / "data" / "dem" / "metadata.json").read_text())
    rec, now = _recorded(meta), asdict(Config())
    assert {k: v for k, v in rec.items() if now[k] != v} == {}
    assert set(now) - set(rec) == {"reversal_gammas", "reversal_cns_K"}
    assert rec["servo_load_kpz"] == 30.0 and rec["radii"] == (0.575e-3, 0.625e-3, 0.675e-3, 0.725e-3)


@pytest.mark.parametrize("folder", DATA, ids=lambda p: p.name)
def test_each_data_folder_records_the_settings_of_its_metadata(folder):
    """data/X/settings.toml (written by tools/dem_settings.py) = its metadata's
    config, MPI processes and parallel branches, and the branches it holds."""
    meta = json.loads((folder / "metadata.json").read_text())
    cfg, run = read_settings(folder / "settings.toml")
    got = asdict(cfg)
    rec = _recorded(meta)
    assert {k: got[k] for k in rec} == rec
    # what the record lacks is the deck before the field existed, not today's default
    assert {k: got[k] for k in set(got) - set(rec)} == {k: LEGACY[k] for k in set(got) - set(rec)}
    assert (run["np"], run["jobs"]) == (meta["mpi_processes"], meta["parallel_branches"])
    index = json.loads((folder / "index.json").read_text())
    branches = build_plan(cfg, derived(cfg), 1.0, 1.0)[0]
    assert run.get("only") == branches_held(branches, index)
    # the replay's plan writes every file the folder holds
    plan_files = {leg.name + ".csv" for b in branches for leg in b.legs}
    assert {e["file"] for e in index} <= plan_files


def test_old_records_read_as_the_deck_they_ran():
    """data/dem_seed2 was made before the gouge-impedance servo, the held-load rest
    and the reversal legs: its config reads with them off (the defaults have them on)."""
    meta = json.loads((ROOT / "data" / "dem_seed2" / "metadata.json").read_text())
    assert "servo_load_kpz" not in meta["config"]
    cfg = Config.from_dict(meta["config"], "m")
    assert (cfg.servo_load_kpz, cfg.servo_load_filter, cfg.rest_load_held, cfg.reversal_gammas) == (0.0, 0.0, False, ())
    assert Config().servo_load_kpz == 30.0 and Config().reversal_gammas == (2.0, 1.0, 3.0)
    with pytest.raises(Refusal, match="config.seed: missing"):
        Config.from_dict({k: v for k, v in meta["config"].items() if k != "seed"}, "m")


@pytest.mark.usefixtures("fake")
def test_config_replays_a_run_with_its_settings(tmp_path):
    """A run made with --set and --seed writes OUT/settings.toml; `--config` of it
    into a new folder runs the same settings (the same drivers) with no --set."""
    a, b = tmp_path / "a", tmp_path / "b"
    assert _run(["--seed", "3", "--set", "gamma_max=1.2", "--set", "reversal_gammas=", "--jobs", "2"], a) == 0
    cfg, run = read_settings(a / "settings.toml")
    assert (cfg.seed, cfg.gamma_max, cfg.reversal_gammas, run) == (3, 1.2, (), {"np": 1, "jobs": 2})
    assert dem_main(["run", "--quiet", "--config", str(a / "settings.toml"), "--out", str(b)]) == 0
    ma, mb = (json.loads((d / "metadata.json").read_text()) for d in (a, b))
    assert ma["config"] == mb["config"] and mb["parallel_branches"] == 2
    drivers = sorted(p.name for p in (a / "work").glob("br_*.in"))
    assert drivers and drivers == sorted(p.name for p in (b / "work").glob("br_*.in"))
    for name in drivers:
        assert (a / "work" / name).read_text() == (b / "work" / name).read_text(), name
    # a metadata.json replays too; an explicit option overrides the file
    c = tmp_path / "c"
    assert dem_main(["run", "--quiet", "--config", str(a / "metadata.json"), "--seed", "4", "--out", str(c)]) == 0
    assert json.loads((c / "metadata.json").read_text())["config"] == dict(ma["config"], seed=4)


@pytest.mark.parametrize("text,key", [
    ("[config]\nseed = 1\n", "missing"),                                   # not every field
    ("[run]\nnp = 1\n", "[config]"),
    ("[run]\nnp = 'two'\n[config]\n", "run.np"),
    ("[runs]\n[config]\n", "runs"),
    ("[config\n", "not a settings file"),
])
def test_bad_settings_files_are_refused_in_one_line(fake, tmp_path, capsys, text, key):  # noqa: F811
    f = tmp_path / "s.toml"
    if "seed = 1" not in text and "[config]\n" in text:
        text += settings_text(Config(), {}).split("[config]\n", 1)[1]
    f.write_text(text)
    out = tmp_path / "out"
    assert dem_main(["run", "--quiet", "--config", str(f), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and key in err and str(f) in err, err
    assert not out.exists() and not fake.exists()


def test_a_wrong_type_in_the_config_table_is_named(tmp_path):
    f = tmp_path / "s.toml"
    f.write_text(settings_text(Config(), {}).replace("n_particles = 2500", 'n_particles = "2500"'))
    with pytest.raises(Refusal, match="config.n_particles: must be int"):
        read_settings(f)
    f.write_text(settings_text(Config(), {}).replace("rest_load_held = true", "rest_load_held = 1"))
    with pytest.raises(Refusal, match="config.rest_load_held: must be bool"):
        read_settings(f)


def test_config_and_smoke_are_refused_together(tmp_path, capsys):
    f = tmp_path / "s.toml"
    f.write_text(settings_text(Config(), {}))
    assert dem_main(["run", "--smoke", "--config", str(f), "--out", str(tmp_path / "o")]) == 2
    assert "--config, --smoke" in capsys.readouterr().err


def test_the_committed_ensemble_holds_finished_seeds_of_its_settings():
    """data/ensemble: every seed folder is a complete `dem run` of the ensemble's
    settings with its own seed (so `dem ensemble --out data/ensemble` keeps it and
    runs only the seeds it lacks), and the mean covers exactly those seeds."""
    from dataclasses import replace

    from infilljoint.dem.ensemble import seed_finished

    ens = ROOT / "data" / "ensemble"
    cfg, run = read_settings(ens / "settings.toml")
    seeds = sorted(int(p.name[4:]) for p in ens.glob("seed*") if p.is_dir())
    assert len(seeds) >= 2
    for s in seeds:
        assert seed_finished(ens / f"seed{s}", replace(cfg, seed=s)), s
    meta = json.loads((ens / "metadata.json").read_text())
    assert meta["generator"] == ENSEMBLE and sorted(meta["seeds"]) == seeds
    assert (meta["np"], meta["jobs"]) == (run["np"], run["jobs"])
    index = json.loads((ens / "index.json").read_text())
    assert {e["file"] for e in index} == {e["file"] for e in json.loads((ens / f"seed{seeds[0]}" / "index.json").read_text())}
