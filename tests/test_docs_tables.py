"""The documentation's results tables are what scripts/docs_tables.py writes from their sources."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def docs_tables():
    spec = importlib.util.spec_from_file_location(
        "docs_tables", ROOT / "scripts" / "docs_tables.py"
    )
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return module


def test_committed_tables_match_their_sources(docs_tables):
    stale = [str(p.relative_to(ROOT)) for p in docs_tables.stale_pages()]
    assert not stale, f"tables differ from their sources in {stale}: run scripts/docs_tables.py"


def test_every_marked_table_is_known_and_filled(docs_tables):
    names = []
    for page in docs_tables.pages():
        for match in docs_tables.MARKER.finditer(page.read_text()):
            names.append(match.group("name"))
            assert match.group("body").startswith("| "), f"{page}: table {match.group('name')}"
    assert {n for n in names if not n.startswith("csv:")} <= set(docs_tables.TABLES)
    assert {"glance", "dreamer-vs-ppo", "sweep-budgets", "update-speed-latest"} <= set(names)


def test_a_hand_edited_table_is_stale(docs_tables, tmp_path):
    readme = (ROOT / "README.md").read_text()
    edited = readme.replace("85.5 %", "95.5 %", 1)
    assert edited != readme
    (tmp_path / "README.md").write_text(edited)
    (tmp_path / "docs").mkdir()
    assert docs_tables.stale_pages(tmp_path) == [tmp_path / "README.md"]


def test_the_ablation_table_is_read_from_its_csv(docs_tables, monkeypatch, tmp_path):
    source = ROOT / "benchmarks" / "results" / "dreamer_ablation" / "ablation.csv"
    copy = tmp_path / "dreamer_ablation"
    copy.mkdir()
    (copy / "ablation.csv").write_text(source.read_text().replace(",6010,101,", ",6010,999,", 1))
    monkeypatch.setattr(docs_tables, "RESULTS", tmp_path)
    assert "| 999 |" in docs_tables.ablation()
