"""Every content hash and cache key, tested by changing each of its real inputs in a
temporary copy, never by replacing the function under test: the run store's code hash
(every package of the ftcbed namespace: orchestration, fdm, controller), and the run key
(scenario, seed, plant, controller)."""
from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

from ftcbed.campaign import store
from ftcbed.campaign.sweep import RunSpec
from ftcbed.resources import scenarios_dir
from ftcbed.scenario.schema import load_scenario


@pytest.fixture(scope="module")
def copy(tmp_path_factory) -> dict[str, Path]:
    """A copy of the three package folders the installed ftcbed is made of."""
    base = tmp_path_factory.mktemp("src")
    roots = {}
    for top, root in store.package_roots().items():
        dst = base / top
        shutil.copytree(root, dst, ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
        roots[top] = dst
    return roots


def test_the_real_code_hash_is_the_hash_of_the_real_sources(copy):
    store.code_version.cache_clear()
    assert store.code_version()["sources_sha256"] == store.sources_sha256(store.package_roots())
    assert store.sources_sha256(copy) == store.sources_sha256(store.package_roots())


@pytest.mark.parametrize("top, rel", [
    ("ftcbed.controller", "proposed.py"),          # a control law
    ("ftcbed.controller", "observer.py"),
    ("ftcbed.fdm", "ideal.py"),                    # a plant
    ("ftcbed.fdm", "jsbsim/plant.py"),
    ("ftcbed.fdm", "faults.py"),
    ("ftcbed", "flight/simulate.py"),              # the loop
    ("ftcbed", "flight/metrics.py"),
    ("ftcbed", "scenario/schema.py"),
])
def test_editing_any_package_changes_the_code_hash(copy, top, rel):
    f = copy[top] / rel
    assert f.is_file(), f
    before = store.sources_sha256(copy)
    text = f.read_bytes()
    try:
        f.write_bytes(text + b"\n# an edit\n")
        assert store.sources_sha256(copy) != before
    finally:
        f.write_bytes(text)
    assert store.sources_sha256(copy) == before


def test_a_new_module_changes_the_hash_and_other_files_do_not(copy):
    before = store.sources_sha256(copy)
    extra = copy["ftcbed.controller"] / "my_law.py"
    notes = copy["ftcbed.controller"] / "NOTES.txt"
    try:
        extra.write_text("K = 1.0\n")
        assert store.sources_sha256(copy) != before
        extra.unlink()
        notes.write_text("not code\n")
        assert store.sources_sha256(copy) == before
    finally:
        extra.unlink(missing_ok=True)
        notes.unlink(missing_ok=True)


def _spec(**kw) -> RunSpec:
    sc = load_scenario(scenarios_dir() / "paper-calm.yaml", kw.pop("overrides", ()))
    d = dict(index=0, point=(), seed=1, plant="jsbsim", controller="proposed",
             scenario=json.loads(json.dumps(sc.to_dict(), default=str)))
    d.update(kw)
    return RunSpec(**d)


@pytest.mark.parametrize("change", [
    {"plant": "ideal"}, {"controller": "fractional"},
    {"overrides": ("faults.0.magnitude=0.6",)}, {"overrides": ("duration_s=41.0",)},
    {"overrides": ("reference.prefilter_bandwidth_rad_s=4.0",)},
])
def test_each_input_of_the_run_key_changes_the_run_id(change):
    assert store.run_id(_spec(**change)) != store.run_id(_spec())


def test_the_seed_changes_the_run_id_only_where_it_can_change_the_flight():
    """Turbulence draws from the seed: another seed is another run. Calm air without
    sensors on a built-in plant flies the same for every seed: one run (issue 26)."""
    gusty = ("wind={model: physical, turbulence: {intensity: light}}",)
    assert store.run_id(_spec(seed=2, overrides=gusty)) != store.run_id(_spec(overrides=gusty))
    noisy = ("sensors={preset: adis16470_ins}",)
    assert store.run_id(_spec(seed=2, overrides=noisy)) != store.run_id(_spec(overrides=noisy))
    assert store.run_id(_spec(seed=2)) == store.run_id(_spec())


def test_the_run_id_is_a_pure_function_of_its_inputs():
    assert store.run_id(_spec()) == store.run_id(_spec())


def test_a_plugin_module_that_does_not_parse_still_leaves_the_others_hashed(tmp_path, monkeypatch):
    """plugin_sources walks every module a plug-in imports: one that is no valid Python (its
    file is still listed, so editing it changes the hash) does not end the walk; the
    modules after it are listed too."""
    from ftcbed.campaign.store import plugin_sources
    (tmp_path / "mut28_plugin.py").write_text("import mut28_good\nimport mut28_broken\n")
    (tmp_path / "mut28_good.py").write_text("X = 1\n")
    (tmp_path / "mut28_broken.py").write_text("def (:\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    names = [n for n, _ in plugin_sources("mut28_plugin")]
    assert names == ["mut28_broken", "mut28_good", "mut28_plugin"]


def test_a_plugins_relative_imports_resolve_at_each_level(tmp_path, monkeypatch):
    """`from . import x` and `from .. import y` in a plug-in inside a package: the modules
    they name (x beside it, y one package up) are among its sources."""
    from ftcbed.campaign.store import plugin_sources
    sub = tmp_path / "mut28pkg" / "sub"
    sub.mkdir(parents=True)
    (tmp_path / "mut28pkg" / "__init__.py").write_text("")
    (tmp_path / "mut28pkg" / "up.py").write_text("Y = 2\n")
    (sub / "__init__.py").write_text("")
    (sub / "beside.py").write_text("X = 1\n")
    (sub / "law.py").write_text("from . import beside\nfrom .. import up\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    names = [n for n, _ in plugin_sources("mut28pkg.sub.law")]
    assert {"mut28pkg.sub.beside", "mut28pkg.up", "mut28pkg.sub.law"} <= set(names)


def test_the_wrapper_cache_key_covers_the_generators_source(tmp_path):
    """Found by the fcs mutants: the wrapped aircraft's cache was keyed by the aircraft's
    files and WRAPPER_VERSION only, so an edited fcs.py flew the stale cached XML. The
    cache folder's name now carries the generator's source hash: edit either source file
    in a copy and the key changes; the key of the real files is the one the plant uses."""
    from ftcbed.fdm.jsbsim import aircraft as ac
    assert sorted(p.name for p in ac.WRAPPER_SOURCES) == ["aircraft.py", "fcs.py", "trim.py"]
    assert all(p.is_file() for p in ac.WRAPPER_SOURCES)
    copies = []
    for p in ac.WRAPPER_SOURCES:
        c = tmp_path / p.name
        c.write_bytes(p.read_bytes())
        copies.append(c)
    base = ac.generator_sha256(tuple(copies))
    assert base == ac.generator_sha256()
    for c in copies:
        text = c.read_bytes()
        c.write_bytes(text + b"\n# an edit\n")
        assert ac.generator_sha256(tuple(copies)) != base, c.name
        c.write_bytes(text)
    wrapped = ac.resolve_aircraft("c172x")
    assert wrapped.root.name.endswith("-" + base[:8])
