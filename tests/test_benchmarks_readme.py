"""benchmarks/README.md's tables and index are those `benchmarks/make_readme.py` renders from
benchmarks/results/, every script is indexed, and every result file says where it came from."""
import importlib.util
import json
import shutil
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
BENCH = ROOT / "benchmarks"


def _generator():
    spec = importlib.util.spec_from_file_location("make_readme", BENCH / "make_readme.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_readme_is_current():
    gen = _generator()
    text = (BENCH / "README.md").read_text(encoding="utf-8")
    assert gen.render(text) == text, "run .venv/bin/python benchmarks/make_readme.py"


def test_every_script_is_in_the_index():
    gen = _generator()
    scripts = {p.name for p in BENCH.glob("*.py")} - set(gen.TOOLS)
    assert scripts - set(gen.INDEX) == set()
    assert {s for s in gen.INDEX if not (BENCH / s).is_file()} == set()


def test_every_result_file_has_its_provenance():
    for p in sorted((BENCH / "results").glob("*.json")):
        meta = json.loads(p.read_text(encoding="utf-8")).get("meta")
        assert isinstance(meta, dict), p.name
        assert {"commit", "machine", "load", "date"} <= set(meta), p.name
        if p.name.endswith(".tables.json"):
            assert meta["provenance"].startswith("transcribed from benchmarks/README.md at commit ")
            assert "rerun with" in meta["provenance"]


def test_no_script_edits_sys_path():
    for p in BENCH.glob("*.py"):
        assert "sys.path.insert" not in p.read_text(encoding="utf-8"), p.name


def test_a_changed_figure_makes_the_readme_stale(tmp_path, monkeypatch):
    gen = _generator()
    shutil.copytree(BENCH / "results", tmp_path / "results")
    f = tmp_path / "results" / "penetration_table.tables.json"
    data = json.loads(f.read_text(encoding="utf-8"))
    data["tables"]["1"]["rows"][0][1] = "changed"
    f.write_text(json.dumps(data), encoding="utf-8")
    monkeypatch.setattr(gen, "HERE", tmp_path)
    text = (BENCH / "README.md").read_text(encoding="utf-8")
    assert gen.render(text) != text
