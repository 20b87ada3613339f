"""Provenance is written once (ftcbed.provenance): a run's meta and the campaign store's key
and run.json carry the same aircraft hash and the same git commit."""
from __future__ import annotations

import shutil
from pathlib import Path

from ftcbed import provenance as prov
from ftcbed.campaign import store
from ftcbed.campaign.sweep import expand

ROOT = Path(__file__).resolve().parent.parent
CALM = ROOT / "scenarios" / "paper-calm.yaml"


def _spec():
    return expand(CALM, seeds=(1,), plants=("ideal",)).specs[0]


def test_meta_and_run_key_hash_the_aircraft_alike():
    """The aircraft sha256 of a run's meta (provenance) equals the run store key's."""
    meta_hash = prov.provenance()["aircraft_xml_sha256"]
    assert store.run_key(_spec())["aircraft_sha256"] == meta_hash
    assert len(meta_hash) == 64


def test_aircraft_hash_changes_with_one_byte(tmp_path, monkeypatch):
    """The hash covers every aircraft XML file: one byte changed in a copy changes it."""
    copy = tmp_path / "aircraft"
    shutil.copytree(prov.aircraft_dir(), copy)
    monkeypatch.setattr(prov, "aircraft_dir", lambda: copy)
    prov.aircraft_sha256.cache_clear()
    try:
        same = prov.aircraft_sha256()
        f = sorted(copy.rglob("*.xml"))[-1]
        f.write_bytes(f.read_bytes() + b" ")
        prov.aircraft_sha256.cache_clear()
        assert prov.aircraft_sha256() != same
    finally:
        prov.aircraft_sha256.cache_clear()


def test_store_records_the_provenance_commit():
    """run.json's git_commit is provenance's (with '+dirty' for a changed checkout)."""
    doc = store.run_document(_spec(), {"status": "completed"})
    assert doc["git_commit"] == prov.git_commit()
