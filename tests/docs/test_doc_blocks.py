"""Every code block of the README and the documentation site runs: Python blocks as scripts,
shell blocks command by command (each page's in one folder, in order, so a page's ``plan`` feeds
its ``track``), TOML blocks load as scenarios (a fragment inside a small base scene). A block
that cannot run here (the install, the test suite itself, the site build, the full benchmark)
is named in :data:`NOT_RUN` with the reason, and its ``auvopt`` commands are still parsed by the
command line's own parser, so an option the code no longer has fails here too.

A block right after ``<!-- file: NAME -->`` is a file of the page's example: it is written as
``NAME`` into the page's folder before the page's shell commands run (a scenario the commands
plan, a script they call), and checked there rather than on its own."""

from __future__ import annotations

import os
import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest
from helpers import scene_toml

ROOT = Path(__file__).resolve().parents[2]
PAGES = sorted(
    [ROOT / "README.md", *(ROOT / "docs").rglob("*.md")], key=lambda p: p.relative_to(ROOT)
)
FENCE = re.compile(r"(?:<!-- file: (\S+) -->\s*\n)?^```([a-z]*)[^\n]*\n(.*?)^```", re.M | re.S)
SHELL = {"bash", "sh", "console", "shell"}

NOT_RUN = {
    "python -m pip install": "the test environment is the install",
    "python -m pytest": "this is the test suite",
    "mkdocs build": "tests/docs/test_docs.py builds the site (strict)",
    "auvopt bench": (
        "the benchmark suite runs for an hour (tests/benchmarks/test_bench.py runs --quick)"
    ),
}
"""Commands the suite does not run, by their start, with the reason."""

BASE_SCENE = scene_toml(name="doc-fragment", upper=(500, 500, 200), start=(20, 20, 50),
                        goal=(480, 480, 50), waypoints=5)  # fmt: skip
"""The scene a TOML fragment (a ``[seabed]`` or ``[current]`` table alone) is tried in."""


def blocks(page: Path, files: bool = False) -> list[tuple[str, str, int]]:
    """``(language, text, line)`` of every fenced block of ``page`` that is not a file of the
    example; with ``files``, ``(name, text, line)`` of those that are."""
    text = page.read_text(encoding="utf-8")
    return [
        (m[1] if files else m[2], m[3], text[: m.start()].count("\n") + 1)
        for m in FENCE.finditer(text)
        if bool(m[1]) == files
    ]


def commands(text: str, lang: str) -> list[str]:
    """The commands of a shell block: ``$ `` lines of a console block, else every line;
    continuation lines joined, comments dropped."""
    lines = text.replace("\\\n", " ").splitlines()
    if lang == "console":
        lines = [ln[2:] for ln in lines if ln.startswith("$ ")]
    out = []
    for ln in lines:
        ln = ln.split(" #", 1)[0].strip()
        if ln and not ln.startswith("#"):
            out.extend(part.strip() for part in ln.split("&&"))
    return out


def _cases():
    for page in PAGES:
        found = blocks(page)
        shell = [(lang, t, n) for lang, t, n in found if lang in SHELL]
        if shell:
            shell = [("files", "", 0), *shell]
            yield pytest.param(page, shell, id=f"{page.relative_to(ROOT)}:shell")
        for lang, t, n in found:
            if lang in ("python", "toml"):
                yield pytest.param(page, [(lang, t, n)], id=f"{page.relative_to(ROOT)}:{n}")


def _env():
    return {**os.environ, "MPLBACKEND": "Agg"}


def _parse_auvopt(cmd: str, where: str):
    from auvopt.cli import build_parser

    argv = shlex.split(cmd)[1:]
    try:
        build_parser().parse_args(argv)
    except SystemExit as exc:  # --help / --version
        assert exc.code == 0, f"{where}: {cmd}"
    except ValueError as exc:
        pytest.fail(f"{where}: `{cmd}` is not a valid command line: {exc}")


@pytest.mark.parametrize(("page", "found"), list(_cases()))
def test_doc_block_runs(page, found, tmp_path):
    where = page.relative_to(ROOT)
    for lang, text, line in found:
        at = f"{where}:{line}"
        if lang == "files":
            for name, body, _ in blocks(page, files=True):
                (tmp_path / name).write_text(body, encoding="utf-8")
        elif lang == "python":
            r = subprocess.run(
                [sys.executable, "-c", text], cwd=tmp_path, env=_env(),
                capture_output=True, text=True, timeout=900,
            )  # fmt: skip
            assert r.returncode == 0, f"{at}\n{r.stderr[-3000:]}"
        elif lang == "toml":
            from auvopt.planning.scenario import Scenario

            full = text if "[mission]" in text else BASE_SCENE + text
            Scenario.from_toml(full, source=str(at))
        else:
            for cmd in commands(text, lang):
                skip = next((k for k in NOT_RUN if cmd.startswith(k)), None)
                if skip is not None:
                    if cmd.startswith("auvopt "):
                        _parse_auvopt(cmd, at)
                    continue
                argv = shlex.split(cmd)
                if argv[0] == "auvopt":
                    argv = [sys.executable, "-m", "auvopt", *argv[1:]]
                r = subprocess.run(
                    argv, cwd=tmp_path, env=_env(), capture_output=True, text=True, timeout=900
                )
                assert r.returncode == 0, f"{at}: `{cmd}` exit {r.returncode}\n{r.stderr[-3000:]}"


def test_not_run_is_narrow():
    """Each not-run prefix is met by some block (a stale entry would hide nothing, but it would
    be a rule about nothing)."""
    seen = {
        k
        for page in PAGES
        for lang, text, _ in blocks(page)
        if lang in SHELL
        for cmd in commands(text, lang)
        for k in NOT_RUN
        if cmd.startswith(k)
    }
    assert seen == set(NOT_RUN)
