"""The docs point at things that exist: NOTES citations, "Implemented in:" pointers, equation numbers.

Mechanical checks, so that a renamed function, a renumbered note or an equation cited in code but
missing from docs/MODEL.md fails here instead of leaving a stale pointer:
- every "NOTES n" cited anywhere in the repository is a numbered point of docs/NOTES.md, and the
  docs cite no note without its number;
- every function named on an "Implemented in:" line of docs/MODEL.md exists (taichi_flap modules
  are imported and the name looked up; kernels/*.py are parsed with `ast`, so Taichi is not needed);
- every equation number cited as "Eq. 3-NN" (the thesis's) or "Eq. M-n" (the momentum model's,
  docs/MODEL.md 6b) in a comment or docstring of the package appears in docs/MODEL.md.
"""
import ast
import importlib
import io
import os
from pathlib import Path
import re
import tokenize

ROOT = Path(__file__).resolve().parent.parent
DOCS = ROOT / "docs"
MODEL = DOCS / "MODEL.md"
NOTES = DOCS / "NOTES.md"
SKIP_DIRS = {".git", ".venv", "venv", "build", "dist", "__pycache__", ".pytest_cache", "node_modules"}
SKIP_TOP = {"runs"}  # the default output folder of runs at the repository root (taichi_flap/runs/ is code)
CITATION = re.compile(r"\bNOTES\s+(\d+(?:\s*(?:,|and)\s*\d+)*)")
POINTER_LINE = re.compile(r"^\s*Implemented in:(.*)$")
POINTER_TOKEN = re.compile(r"(?P<path>[\w./]+\.py)|`(?P<name>[^`]+)`")
EQ_NUMBER = r"(?:3|M)-\d+"
EQUATION = re.compile(rf"\bEqs?\.\s*({EQ_NUMBER}(?:\s*(?:\.\.|/|,|and|–)\s*{EQ_NUMBER})*)")


def repository_files(suffixes):
    """The repository's files with these suffixes (virtualenvs, caches, run folders and builds left out)."""
    for folder, dirs, files in os.walk(ROOT):
        dirs[:] = sorted(d for d in dirs if d not in SKIP_DIRS and not d.endswith(".egg-info")
                         and not (Path(folder) == ROOT and d in SKIP_TOP))
        for name in sorted(files):
            if Path(name).suffix in suffixes:
                yield Path(folder) / name


def note_numbers() -> set:
    """The numbered points of docs/NOTES.md ("1. ..." at the start of a line)."""
    return {int(m.group(1)) for m in re.finditer(r"^(\d+)\.\s", NOTES.read_text(), re.M)}


def test_notes_are_numbered_one_to_n():
    numbers = note_numbers()
    assert numbers == set(range(1, max(numbers) + 1)), sorted(numbers)
    assert len(numbers) >= 10  # the original ten points at least (their citations predate this file)


def test_every_notes_citation_resolves():
    numbers = note_numbers()
    stale = []
    for path in repository_files({".py", ".md", ".yaml", ".yml", ".ipynb", ".toml"}):
        for lineno, line in enumerate(path.read_text(errors="replace").splitlines(), 1):
            for m in CITATION.finditer(line):
                for n in re.findall(r"\d+", m.group(1)):
                    if int(n) not in numbers:
                        stale.append(f"{path.relative_to(ROOT)}:{lineno}: NOTES {n}")
    assert not stale, "citations of notes that docs/NOTES.md does not have:\n" + "\n".join(stale)


def test_docs_cite_notes_by_number():
    bare = []
    for path in sorted(DOCS.glob("*.md")):
        if path == NOTES:
            continue
        for lineno, line in enumerate(path.read_text().splitlines(), 1):
            for m in re.finditer(r"\bNOTES\b(?!\s+\d)(?!\s+n\b)(?!\.md)", line):
                bare.append(f"{path.relative_to(ROOT)}:{lineno}: {line.strip()[:80]}")
    assert not bare, "cite a note by its number (NOTES n):\n" + "\n".join(bare)


def implemented_in_pointers() -> list:
    """(MODEL.md line number, file path, function name) for every name on an "Implemented in:" line."""
    pointers = []
    for lineno, line in enumerate(MODEL.read_text().splitlines(), 1):
        m = POINTER_LINE.match(line)
        if not m:
            continue
        path = None
        for tok in POINTER_TOKEN.finditer(m.group(1)):
            if tok.group("path"):
                path = tok.group("path")
            else:
                assert path is not None, f"MODEL.md:{lineno}: a name before any file: {tok.group('name')}"
                pointers.append((lineno, path, tok.group("name")))
    return pointers


def defined_names(path: Path) -> set:
    """Top-level functions and classes of a source file, and the methods of its classes as Class.method."""
    names = set()
    for node in ast.parse(path.read_text()).body:
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            names.add(node.name)
        if isinstance(node, ast.ClassDef):
            names |= {f"{node.name}.{n.name}" for n in node.body if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef))}
    return names


def pointer_exists(path: str, name: str) -> bool:
    if path.startswith("kernels/"):  # Taichi kernels: read the source, do not import taichi
        return name in defined_names(ROOT / path)
    module = importlib.import_module(path[:-3].replace("/", "."))
    obj = module
    for part in name.split("."):
        if not hasattr(obj, part):
            return False
        obj = getattr(obj, part)
    return callable(obj)


def test_model_md_points_at_kernel_and_reference_functions():
    pointers = implemented_in_pointers()
    files = {p for _, p, _ in pointers}
    assert {"kernels/bemt.py", "taichi_flap/engine/reference.py"} <= files, files
    text = MODEL.read_text()
    # every model section from the wing geometry (§2) to the tandem wings (§12) names its functions
    for section in range(2, 13):
        body = re.search(rf"^## {section}\. .*?(?=^## |\Z)", text, re.M | re.S)
        assert body and "Implemented in:" in body.group(0), f"MODEL.md section {section} has no pointer"
    missing = [f"MODEL.md:{ln}: {path} `{name}`" for ln, path, name in pointers
               if not (ROOT / path).is_file() or not pointer_exists(path, name)]
    assert not missing, "Implemented-in pointers to functions that do not exist:\n" + "\n".join(missing)


def test_pointer_check_can_fail():
    """The existence check rejects a name that is not there (so the test above can fail)."""
    assert pointer_exists("kernels/bemt.py", "evaluate_swarm")
    assert not pointer_exists("kernels/bemt.py", "no_such_kernel_function")
    assert pointer_exists("taichi_flap/engine/reference.py", "evaluate")
    assert not pointer_exists("taichi_flap/engine/reference.py", "no_such_reference_function")


def code_equation_numbers() -> dict:
    """{"3-NN" or "M-n": first place} for every Eq. cited in a comment or docstring of kernels/ and taichi_flap/."""
    cited = {}
    for path in repository_files({".py"}):
        rel = path.relative_to(ROOT)
        if rel.parts[0] not in ("kernels", "taichi_flap"):
            continue
        for tok in tokenize.generate_tokens(io.StringIO(path.read_text()).readline):
            if tok.type not in (tokenize.COMMENT, tokenize.STRING):
                continue
            for m in EQUATION.finditer(tok.string):
                for eq in re.findall(EQ_NUMBER, m.group(1)):
                    cited.setdefault(eq, f"{rel}:{tok.start[0]}")
    return cited


def test_every_equation_cited_in_code_is_in_model_md():
    cited = code_equation_numbers()
    assert "3-39" in cited and "3-44" in cited  # the scan sees the kernels' comments
    assert "M-2" in cited and "M-7" in cited  # ... and the momentum model's equations
    text = MODEL.read_text()
    missing = [f"Eq. {eq} (first cited at {where})" for eq, where in sorted(cited.items())
               if not re.search(rf"(?<![\d-]){re.escape(eq)}(?!\d)", text)]
    assert not missing, "equations cited in code but absent from docs/MODEL.md:\n" + "\n".join(missing)
