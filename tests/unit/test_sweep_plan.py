"""The sweep file: members, ids, seeds, and its one-line errors (no member is run here)."""
from __future__ import annotations

import json

import pytest

from slipsim.cli import main
from slipsim.errors import ConfigError
from slipsim.sweep import make_member, member_id, plan_sweep, replica_seed

SMALL = '''base = "{base}"
seed = 7
replicas = {replicas}
[set]
"slider.nx" = 4
"run.steps" = 50
[grid]
"damping.q" = {q}
[zip]
"load.gravity" = [5e3, 1e4]
"piston.velocity" = [0.05, 0.1]
'''


def sweep_file(tmp_path, text=None, name="s.toml", **fmt):
    values = dict(base="thesis", replicas=1, q="[0.1, 0.2]") | fmt
    path = tmp_path / name
    path.write_text(text if text is not None else SMALL.format(**values))
    return path


def test_grid_times_zip_gives_every_combination_with_the_zip_lists_taken_together(tmp_path):
    s = plan_sweep(sweep_file(tmp_path, replicas=2))
    points = [(m.point["damping.q"], m.point["load.gravity"], m.point["piston.velocity"], m.replica)
              for m in s.members]
    assert points == [(q, g, v, r) for q in (0.1, 0.2) for g, v in ((5e3, 0.05), (1e4, 0.1))
                      for r in (0, 1)]
    assert s.swept == ("damping.q", "load.gravity", "piston.velocity")
    assert all(m.config.slider.nx == 4 and m.config.integrator.threads == 1 for m in s.members)
    assert len({m.id for m in s.members}) == 8


def test_each_replica_has_one_seed_for_every_point_spawned_from_the_sweep_seed(tmp_path):
    s = plan_sweep(sweep_file(tmp_path, replicas=3))
    by_replica = {}
    for m in s.members:
        by_replica.setdefault(m.replica, set()).add(m.config.seed)
        assert m.seed == m.config.seed == replica_seed(7, m.replica)
    assert all(len(seeds) == 1 for seeds in by_replica.values())
    assert len({next(iter(v)) for v in by_replica.values()}) == 3
    assert all(0 <= replica_seed(seed, r) < 2**63 for seed in (0, 2**63 - 1) for r in range(4))


def test_adding_grid_values_or_replicas_keeps_every_existing_member_id_and_seed(tmp_path):
    small = plan_sweep(sweep_file(tmp_path, name="a.toml"))
    larger = plan_sweep(sweep_file(tmp_path, name="b.toml", q="[0.05, 0.1, 0.2]", replicas=2))
    old = {m.id: m.seed for m in small.members}
    new = {m.id: m.seed for m in larger.members}
    assert old.items() <= new.items()
    assert len(new) == 12


def test_member_id_is_the_resolved_configuration_without_threads():
    a = make_member("thesis", ["run.steps=10"])
    assert a.id == make_member("thesis", ["run.steps=10", "damping.q=0.1"]).id  # the default
    assert a.id != make_member("thesis", ["run.steps=11"]).id
    assert a.config.integrator.threads == 1
    import slipsim

    assert a.id == member_id(slipsim.load_config("thesis", ["run.steps=10", "integrator.threads=3"]))


def test_base_is_a_path_relative_to_the_sweep_file(tmp_path):
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "mine.toml").write_text("[slider]\nnx = 3\n")
    s = plan_sweep(sweep_file(tmp_path / "sub", base="mine.toml"))
    assert {m.config.slider.nx for m in s.members} == {4}  # [set] wins over the base
    s2 = plan_sweep(sweep_file(tmp_path / "sub", name="t.toml",
                               text='base = "mine.toml"\nseed = 1\n'))
    assert s2.members[0].config.slider.nx == 3 and s2.base == "mine.toml"


BAD = {
    "unknown top-level key": ('base = "thesis"\nseed = 1\nreplica = 2\n', "replica: unknown key"),
    "no base": ("seed = 1\n", "base: required"),
    "no such base": ('base = "nope"\nseed = 1\n', "base: no such file"),
    "no seed": ('base = "thesis"\n', "seed: required"),
    "seed not an integer": ('base = "thesis"\nseed = 1.5\n', "seed: must be an integer"),
    "negative seed": ('base = "thesis"\nseed = -1\n', "seed: must be an integer in [0,"),
    "no replicas": ('base = "thesis"\nseed = 1\nreplicas = 0\n', "replicas: must be an integer in [1,"),
    "empty grid list": ('base = "thesis"\nseed = 1\n[grid]\n"damping.q" = []\n',
                        "[grid] damping.q: must be a non-empty list"),
    "grid value not a list": ('base = "thesis"\nseed = 1\n[grid]\n"damping.q" = 0.1\n',
                              "[grid] damping.q: must be a non-empty list"),
    "unequal zip": ('base = "thesis"\nseed = 1\n[zip]\n"damping.q" = [0.1]\n"load.gravity" = [1e3, 2e3]\n',
                    "[zip]: every list must have the same length (damping.q has 1, load.gravity has 2)"),
    "key in set and grid": ('base = "thesis"\nseed = 1\n[set]\n"damping.q" = 0.1\n[grid]\n"damping.q" = [0.2]\n',
                            "damping.q: given in both [set] and [grid]"),
    "seed swept": ('base = "thesis"\nseed = 1\n[grid]\nseed = [1, 2]\n', "[grid] seed: cannot be swept or set"),
    "threads set": ('base = "thesis"\nseed = 1\n[set]\n"integrator.threads" = 2\n',
                    "[set] integrator.threads: cannot be swept or set"),
    "unknown config key": ('base = "thesis"\nseed = 1\n[grid]\n"damping.qq" = [0.1]\n', "damping.qq"),
    "config value out of range": ('base = "thesis"\nseed = 1\n[grid]\n"damping.q" = [0.1, 2.0]\n',
                                  "member damping.q=2.0: damping.q: must be"),
    "repeated grid value": ('base = "thesis"\nseed = 1\n[grid]\n"damping.q" = [0.1, 0.1]\n',
                            "give the same configuration"),
    "invalid TOML": ('base = \n', "invalid TOML"),
}


@pytest.mark.parametrize("name", list(BAD))
def test_a_sweep_file_that_cannot_plan_is_a_one_line_error_with_exit_2_and_nothing_written(
        tmp_path, capsys, name):
    text, expected = BAD[name]
    path = sweep_file(tmp_path, text=text)
    with pytest.raises(ConfigError, match=None) as exc:
        plan_sweep(path)
    assert expected in str(exc.value)
    out = tmp_path / "out"
    assert main(["sweep", str(path), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("slipsim: error: ") and expected in err[0]
    assert not out.exists()


@pytest.mark.parametrize("args, expected", [
    (["--out", "{file}"], "--out: {file} exists and is not a directory"),
    (["--out", "{dir}", "--scheduler", "tcp://x:1", "--dask", "local"], "--scheduler, --dask (or client): give at most one of them"),
    (["--out", "{dir}", "--workers", "0"], "--workers: must be ≥ 1 (got 0)"),
])
def test_bad_sweep_command_options_are_one_line_errors(tmp_path, capsys, args, expected):
    path = sweep_file(tmp_path)
    (tmp_path / "afile").write_text("x")
    names = dict(file=str(tmp_path / "afile"), dir=str(tmp_path / "out"))
    assert main(["sweep", str(path), *[a.format(**names) for a in args]]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"slipsim: error: {expected.format(**names)}"]
    assert not (tmp_path / "out").exists()


def test_a_missing_sweep_file_or_out_is_exit_2(tmp_path, capsys):
    assert main(["sweep", str(tmp_path / "none.toml"), "--out", str(tmp_path / "o")]) == 2
    assert "no such sweep file" in capsys.readouterr().err
    assert main(["sweep", str(sweep_file(tmp_path))]) == 2
    assert "required: --out" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


def test_manifest_fields_of_a_planned_member_are_plain_json(tmp_path):
    from slipsim.sweep.driver import _manifest
    from slipsim.sweep.member import MemberResult

    s = plan_sweep(sweep_file(tmp_path))
    m = json.loads(json.dumps(_manifest(s, {x.id: MemberResult("pending") for x in s.members})))
    assert m["seed"] == 7 and m["replicas"] == 1 and m["sweep_file"].startswith('base = "thesis"')
    first = m["members"][0]
    assert first["overrides"] == ["slider.nx=4", "run.steps=50", "damping.q=0.1",
                                  "load.gravity=5000.0", "piston.velocity=0.05"]
    assert first["status"] == "pending" and first["point"]["damping.q"] == 0.1


def test_a_sub_action_of_sweep_gets_the_arguments_after_its_name(tmp_path, monkeypatch):
    from slipsim.sweep import cli

    seen = []

    def add(p):
        p.add_argument("directory")
        p.add_argument("--out")

    monkeypatch.setitem(cli.ACTIONS, "act", cli.Action("an action", add,
                                                       lambda a: seen.append(a) or 0))
    assert main(["sweep", "act", "D", "--out", "F"]) == 0
    assert (seen[0].directory, seen[0].out) == ("D", "F")


def test_sweep_options_may_come_before_the_sweep_file(tmp_path, capsys):
    assert main(["sweep", "--workers", "0", str(sweep_file(tmp_path)), "--out",
                 str(tmp_path / "o")]) == 2
    assert capsys.readouterr().err.strip() == "slipsim: error: --workers: must be ≥ 1 (got 0)"
    assert main(["sweep", "--help"]) == 0
    assert "--scheduler ADDRESS" in capsys.readouterr().out


def test_the_example_sweep_plans_its_twelve_members():
    from pathlib import Path

    s = plan_sweep(Path(__file__).resolve().parents[2] / "examples" / "sweep.toml")
    assert len(s.members) == 12 and s.swept == ("damping.q", "load.gravity")
    assert all(m.config.run.time == 1.0 for m in s.members)
