"""Every documentation path that code, scenes, tests, README, benchmarks and docs name exists in
the repository, every cited section of docs/ exists, and nothing points outside the repository."""
import functools
import os
import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SKIP = {".git", ".venv", "__pycache__", "results", "node_modules"}
SUFFIXES = {".py", ".md", ".toml", ".txt", ".cfg"}

MD_PATH = re.compile(r"(?<![\w./-])((?:\.\.?/)?(?:[\w.-]+/)*[\w-]+\.md)\b")
SECTION = re.compile(r"(docs/[\w-]+\.md)`? §(\d+(?:\.\d+)?)(?:[-–](\d+))?(?:,? (?:and )?§(\d+(?:\.\d+)?))?")
OUTSIDE = re.compile(r"\.\./shared|/work/|reference/physics-notes|physics-notes\.md|stack-notes|ARCHITECTURE\.md"
                     r"|\bMODEL\.md|\bINTERFACE\.md")


def _walk(root: Path):
    for d, dirs, files in os.walk(root):
        dirs[:] = sorted(x for x in dirs if x not in SKIP)
        for f in sorted(files):
            yield Path(d) / f


def _files():
    for p in _walk(ROOT):
        if p.suffix in SUFFIXES and p.name != "test_docs.py":
            yield p


@functools.lru_cache(maxsize=None)
def _names(root: Path) -> frozenset:
    return frozenset(p.name for p in _walk(root))


def _exists(ref: str, where: Path) -> bool:
    """A path from the repository's root or from the naming file's folder; a bare file name
    anywhere in the repository."""
    if "/" not in ref:
        return ref in _names(ROOT)
    return (ROOT / ref).is_file() or (where.parent / ref).resolve().is_file()


def sections(doc: Path) -> set[str]:
    """Section numbers of a document's headings: '## §2 ...', '## 4. ...', '### 4.1 ...'."""
    out = set()
    for line in doc.read_text(encoding="utf-8").splitlines():
        m = re.match(r"#+\s+§?(\d+(?:\.\d+)?)[.\s]", line)
        if m:
            out.add(m.group(1))
    return out


def missing_documents():
    bad = []
    for p in _files():
        text = p.read_text(encoding="utf-8")
        for m in MD_PATH.finditer(text):
            if not _exists(m.group(1), p):
                bad.append(f"{p.relative_to(ROOT)}: {m.group(1)}")
    return bad


def missing_sections():
    bad, cache = [], {}
    for p in _files():
        for m in SECTION.finditer(p.read_text(encoding="utf-8")):
            doc = ROOT / m.group(1)
            if not doc.is_file():
                continue  # reported by missing_documents
            have = cache.setdefault(doc, sections(doc))
            wanted = [m.group(2)] + ([m.group(3)] if m.group(3) else []) + ([m.group(4)] if m.group(4) else [])
            bad += [f"{p.relative_to(ROOT)}: {m.group(1)} §{w}" for w in wanted if w not in have]
    return bad


QUOTED = re.compile(r'([\w/-]+\.md)`?\)?,?\s+"([^"]{8,}?)"', re.S)


def _plain(text: str) -> str:
    """Whitespace and comment markers of wrapped lines collapsed: 'a\n#: b' -> 'a b'."""
    return " ".join(re.sub(r"(?m)^\s*#:?", " ", text).split())


def missing_quoted_sections():
    """Sections cited by title (`benchmarks/README.md, "Title"`) that no heading begins with."""
    bad, cache = [], {}
    for p in _files():
        for m in QUOTED.finditer(p.read_text(encoding="utf-8")):
            ref, title = m.group(1), _plain(m.group(2))
            doc = ROOT / ref if (ROOT / ref).is_file() else (p.parent / ref).resolve()
            if not doc.is_file():
                continue
            heads = cache.setdefault(doc, [_plain(re.sub(r"^#+\s*(§\d+\s*)?", "", h))
                                           for h in doc.read_text(encoding="utf-8").splitlines()
                                           if h.startswith("#")] + [
                _plain(line) for line in doc.read_text(encoding="utf-8").splitlines()
                if line.startswith("- **")])
            if not any(h.startswith(title) or title in h for h in heads):
                bad.append(f"{p.relative_to(ROOT)}: {ref} \"{title}\"")
    return bad


def outside_references():
    bad = []
    for p in _files():
        for i, line in enumerate(p.read_text(encoding="utf-8").splitlines(), 1):
            if OUTSIDE.search(line):
                bad.append(f"{p.relative_to(ROOT)}:{i}: {line.strip()[:100]}")
    return bad


def test_every_named_document_exists():
    assert missing_documents() == []


def test_every_cited_section_exists():
    assert missing_sections() == []


def test_every_section_cited_by_title_exists():
    assert missing_quoted_sections() == []


def test_nothing_points_outside_the_repository():
    assert outside_references() == []


def test_the_checks_can_fail(tmp_path, monkeypatch):
    doc = tmp_path / "docs" / "model.md"
    doc.parent.mkdir()
    doc.write_text("# Model\n\n## §1 The law\n\n### 4.1 Gas\n")
    gone, outside = "docs/gone" + ".md", "../" + "shared/MODEL" + ".md"  # not named literally here
    (tmp_path / "a.py").write_text(f'"""See docs/model.md §1, docs/model.md §2, {gone}, {outside}."""\n')
    monkeypatch.setattr(sys.modules[__name__], "ROOT", tmp_path)
    assert sections(doc) == {"1", "4.1"}
    assert missing_documents() == [f"a.py: {gone}", f"a.py: {outside}"]
    assert missing_sections() == ["a.py: docs/model.md §2"]
    assert len(outside_references()) == 1
    assert missing_quoted_sections() == []
    (tmp_path / "b.py").write_text('# docs/model.md, "The law" holds; docs/model.md, "No such part"\n')
    assert missing_quoted_sections() == ['b.py: docs/model.md "No such part"']
