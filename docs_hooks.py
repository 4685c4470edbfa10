"""MkDocs hooks of the documentation site (``mkdocs.yml``: ``hooks: [docs_hooks.py]``).

- ``on_config``: the nav's "User guide" section also lists every ``docs/guide/*.md`` page that
  the nav does not name, in file-name order, so a new guide page appears without editing
  ``mkdocs.yml``.
- ``on_files``: the figures of the guide are drawn by auvopt's own code at build time
  (:func:`figures`), never pasted: ``guide/figures/scene_<name>.png`` for every shipped scenario.
- ``on_page_content``: in the API reference, every section pointer ``§N`` (or ``§N–M``) of a
  docstring becomes a link to section N of the formulas page (anchor ``spec-N``).
"""

from __future__ import annotations

import io
import posixpath
import re
from pathlib import Path

GUIDE_SECTION = "User guide"
API_PAGE = "reference/api.md"
FORMULAS_PAGE = "reference/formulas.md"
SECTION = re.compile(r"(?<![\w#-])§(\d+)((?:[–-]\d+)?)")


def _named_pages(nav) -> set[str]:
    out = set()
    for item in nav or []:
        value = next(iter(item.values())) if isinstance(item, dict) else item
        if isinstance(value, list):
            out |= _named_pages(value)
        elif isinstance(value, str):
            out.add(value)
    return out


def extend_guide_nav(nav: list, guide_pages: list[str]) -> list:
    """``nav`` with every page of ``guide_pages`` (``guide/<name>.md``) that it does not name
    appended to its ``GUIDE_SECTION`` section (created at the end if missing)."""
    named = _named_pages(nav)
    extra = [p for p in sorted(guide_pages) if p not in named]
    if not extra:
        return nav
    for item in nav:
        if isinstance(item, dict) and GUIDE_SECTION in item:
            item[GUIDE_SECTION] = [*item[GUIDE_SECTION], *extra]
            return nav
    return [*nav, {GUIDE_SECTION: extra}]


def on_config(config):
    docs = Path(config["docs_dir"])
    pages = [p.relative_to(docs).as_posix() for p in (docs / "guide").glob("*.md")]
    config["nav"] = extend_guide_nav(config["nav"] or [], pages)
    return config


def _scene_png(name: str) -> bytes:
    from auvopt.experiments.plan_figures import paths_figure
    from auvopt.planning.scenario import load_scenario

    sc = load_scenario(name)
    title = f"Scenario {name}: {sc.n_obstacles} obstacles (light: safety margin)"
    fig = paths_figure(sc, {}, title)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=70)
    return buf.getvalue()


def figures() -> dict[str, bytes]:
    """The generated figures by their path in the site."""
    from auvopt.planning.scenario import shipped_scenarios

    return {f"guide/figures/scene_{n}.png": _scene_png(n) for n in shipped_scenarios()}


def on_files(files, config):
    from mkdocs.structure.files import File

    for uri, content in figures().items():
        files.append(File.generated(config, uri, content=content))
    return files


def link_sections(html: str, formulas_url: str) -> str:
    """``html`` with every ``§N`` / ``§N–M`` of its text (not in a tag, not already in a link)
    linked to ``formulas_url#spec-N``."""
    parts = re.split(r"(<[^>]*>)", html)  # text and tags alternate; only text is rewritten
    in_link = 0
    for k, part in enumerate(parts):
        if k % 2:
            in_link += bool(re.match(r"<a[\s>]", part)) - bool(re.match(r"</a\s*>", part))
        elif not in_link:
            parts[k] = SECTION.sub(
                lambda m: f'<a href="{formulas_url}#spec-{m[1]}">§{m[1]}{m[2]}</a>', part
            )
    return "".join(parts)


def on_page_content(html, page, config, files):
    if page.file.src_uri != API_PAGE:
        return html
    here = posixpath.dirname(page.url.rstrip("/") + "/")
    target = files.get_file_from_path(FORMULAS_PAGE).url
    return link_sections(html, posixpath.relpath(target, here or ".") + "/")
