"""The documentation site: `mkdocs build --strict` (warnings are errors, so a broken link or a
broken API reference fails), its generated figures and API pages, the formulas' anchors, and
the hook that puts every docs/guide/*.md page into the nav."""

import re
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest
from helpers import docs_hooks

ROOT = Path(__file__).resolve().parents[2]


def mkdocs_build(config: Path, site: Path):
    return subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "-f", str(config), "-d", str(site)],
        capture_output=True, text=True, timeout=600, cwd=config.parent,
    )  # fmt: skip


@pytest.fixture(scope="module")
def site(tmp_path_factory):
    out = tmp_path_factory.mktemp("site")
    r = mkdocs_build(ROOT / "mkdocs.yml", out)
    assert r.returncode == 0, r.stderr[-3000:]
    assert "WARNING" not in r.stderr
    return out


def test_site_builds_strict_with_api_formulas_and_generated_figures(site):
    api = (site / "reference" / "api" / "index.html").read_text(encoding="utf-8")
    documented = (
        "auvopt.planning.problem.AUVPathProblem",
        "auvopt.viz.scene3d.figure",
        "auvopt.sim.simulate.simulate",
        "auvopt.algorithms.improved_spso.ImprovedSPSO",
    )
    for name in documented:
        assert f'id="{name}"' in api, name
    formulas = (site / "reference" / "formulas" / "index.html").read_text(encoding="utf-8")
    for n in range(1, 12):
        assert f'id="spec-{n}"' in formulas
    from auvopt.planning.scenario import shipped_scenarios

    for name in shipped_scenarios():
        png = (site / "guide" / "figures" / f"scene_{name}.png").read_bytes()
        assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 20_000
    for page in ("benchmarks/report", "results/space1/table", "studies/improved_spso_defaults"):
        assert (site / page / "index.html").is_file(), page


def test_api_reference_links_section_pointers_to_the_formulas_anchors(site):
    api = (site / "reference" / "api" / "index.html").read_text(encoding="utf-8")
    formulas = (site / "reference" / "formulas" / "index.html").read_text(encoding="utf-8")
    targets = re.findall(r'<a href="\.\./formulas/#(spec-\d+)">§', api)
    assert len(targets) > 50  # the docstrings cite many sections
    assert all(f'id="{t}"' in formulas for t in set(targets))
    html = '<p>see §4 and §3–4, <code>x</code> <a href="a#b">§2</a> id="x§5"</p>'
    out = docs_hooks().link_sections(html, "../formulas/")
    assert '<a href="../formulas/#spec-4">§4</a>' in out
    assert '<a href="../formulas/#spec-3">§3–4</a>' in out
    assert out.count("<a ") == 3 and '<a href="a#b">§2</a>' in out  # no link inside a link
    assert 'id="x§5"' in out


def test_extend_guide_nav_adds_unnamed_guide_pages_in_order():
    extend_guide_nav = docs_hooks().extend_guide_nav
    nav = [{"Home": "index.md"}, {"User guide": [{"Plan": "guide/plan.md"}]}]
    out = extend_guide_nav(nav, ["guide/zeta.md", "guide/plan.md", "guide/alpha.md"])
    assert out[1]["User guide"] == [{"Plan": "guide/plan.md"}, "guide/alpha.md", "guide/zeta.md"]
    assert extend_guide_nav([{"Home": "index.md"}], ["guide/a.md"])[-1] == {
        "User guide": ["guide/a.md"]
    }


def _mini_site(tmp_path: Path, extra_page: str) -> Path:
    docs = tmp_path / "docs"
    (docs / "guide").mkdir(parents=True)
    (docs / "index.md").write_text("# Home\n\nSee [plan](guide/plan.md).\n")
    (docs / "guide" / "plan.md").write_text("# Plan\n")
    (docs / "guide" / "seabed.md").write_text(extra_page)
    config = tmp_path / "mkdocs.yml"
    hooks = (ROOT / "docs_hooks.py").as_posix()
    config.write_text(
        textwrap.dedent(
            f"""\
            site_name: t
            hooks: [{hooks}]
            nav:
              - Home: index.md
              - User guide:
                  - Plan: guide/plan.md
            """
        )
    )
    return config


def test_a_new_guide_page_joins_the_nav_and_a_broken_link_fails_the_build(tmp_path):
    config = _mini_site(tmp_path / "ok", "# Seabed\n\nBack to [plan](plan.md).\n")
    r = mkdocs_build(config, tmp_path / "ok" / "site")
    assert r.returncode == 0, r.stderr[-2000:]
    home = (tmp_path / "ok" / "site" / "index.html").read_text(encoding="utf-8")
    assert 'href="guide/seabed/"' in home  # in the nav without naming it in mkdocs.yml
    config = _mini_site(tmp_path / "bad", "# Seabed\n\nSee [missing](nowhere.md).\n")
    r = mkdocs_build(config, tmp_path / "bad" / "site")
    assert r.returncode != 0
    assert "nowhere.md" in r.stderr


INTERNAL = re.compile(r"Issue \d|SPEC §|(?<![\w.~-])/(?:work|tmp|home|root|Users)/")
"""Text no built page may carry: internal notes ("Issue 16 adds ...", "SPEC §3") and absolute
paths of a machine (outside the repository nothing is where a page says)."""


def test_the_internal_notes_pattern_matches_what_it_names():
    for text in ("Issue 16 adds", "see SPEC §4", "/work/wt/scene/x.py", "in /tmp/out", "/home/u"):
        assert INTERNAL.search(text), text
    for text in ("issues/6108", "TMPDIR/auvopt-data", "the issue's", "docs/guide/plan.md"):
        assert not INTERNAL.search(text), text


def test_no_built_page_carries_internal_notes_or_outside_paths(site):
    found = []
    for page in sorted(site.rglob("*.html")):
        text = re.sub(r"<[^>]+>", "", page.read_text(encoding="utf-8"))
        found += [f"{page.relative_to(site)}: {m[0]!r}" for m in INTERNAL.finditer(text)]
    assert not found, "\n".join(found)


def test_the_plan_guide_lists_every_planner(site):
    from auvopt.experiments.registry import ALGORITHMS

    page = (site / "guide" / "plan" / "index.html").read_text(encoding="utf-8")
    for name in ALGORITHMS:
        assert f"<code>{name}</code>" in page, name
