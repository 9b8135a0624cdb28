"""Render report :class:`~flexarm.presentation.section.Section` objects as one self-contained HTML file.

The file opens offline: the style sheet is inline and every figure is embedded as a base64 ``data:`` URI,
so the HTML can be mailed or archived alone.  Figures keep the report's numbers ("Figure 12. …"), tables
keep the number they carry (the report's) or are numbered S1, S2, … in order, and a contents list links every section.  All text is
HTML-escaped; the file is written atomically (:mod:`flexarm.fileio`).
"""

from __future__ import annotations

import base64
import html
import mimetypes
import re
from pathlib import Path

from ..fileio import atomic_write_text, current_path
from .section import Figure, Page, Section, Table

__all__ = ["render_html", "write_html"]

_STYLE = """
body { font-family: system-ui, -apple-system, "Segoe UI", sans-serif; max-width: 1100px; margin: 2em auto;
       padding: 0 1em; color: #222; line-height: 1.45; }
h1 { font-size: 1.6em; } h2 { border-bottom: 1px solid #ccc; padding-bottom: .2em; margin-top: 2em; }
table { border-collapse: collapse; margin: 1em 0; font-size: .88em; }
th, td { border: 1px solid #bbb; padding: .3em .5em; vertical-align: top; text-align: left; }
th { background: #f0f0f0; }
caption { caption-side: top; font-weight: bold; text-align: left; padding: .3em 0; }
figure { margin: 1.5em 0; } figure img { max-width: 100%; border: 1px solid #ddd; }
figcaption { font-size: .92em; margin-top: .3em; }
.verdict-agree { background: #e6f4e6; } .verdict-disagree { background: #fbe3e3; }
.verdict-not-comparable { background: #f4f0e0; }
iframe.embedded-page { width: 100%; height: 1000px; border: 1px solid #ddd; }
nav ol { columns: 2; } code { background: #f4f4f4; padding: 0 .2em; }
"""


def _esc(text) -> str:
    return html.escape(str(text), quote=True)


def _inline(text) -> str:
    """Escaped text with `backticks` shown as code, and citations of flexarm's docs linked to the copy the
    report includes (:mod:`.documents`)."""
    from .documents import DOC_REF, ERRATA_ID, ERRATA_REF

    out = re.sub(r"`([^`]+)`", r"<code>\1</code>", _esc(text))
    out = DOC_REF.sub(lambda m: f'<a href="#doc-{m.group(1)}">{m.group(0)}</a>', out)
    return ERRATA_REF.sub(lambda m: "errata " + re.sub(ERRATA_ID, lambda k: f'<a href="#errata-{k.group(0).lower()}">'
                                                      f"{k.group(0)}</a>", m.group(1)), out)


def _anchor(title: str, used: set) -> str:
    base = re.sub(r"[^a-z0-9]+", "-", title.lower()).strip("-") or "section"
    anchor, k = base, 2
    while anchor in used:
        anchor, k = f"{base}-{k}", k + 1
    used.add(anchor)
    return anchor


def _data_uri(path: Path) -> str:
    mime = mimetypes.guess_type(str(path))[0] or "application/octet-stream"
    # (current_path: a figure written in the same set as the page is still in its temporary file)
    return f"data:{mime};base64," + base64.b64encode(current_path(path).read_bytes()).decode("ascii")


def _verdict_class(cell: str) -> str:
    key = cell.strip().lower()
    if key in ("agree", "disagree", "not comparable"):
        return f' class="verdict-{key.replace(" ", "-")}"'
    return ""


class _Renderer:
    def __init__(self):
        self.table_count = 0
        self.anchors: set = set()

    def table(self, t: Table) -> str:
        # a table with the report's number keeps it; flexarm's own tables are numbered S1, S2, ... so that
        # they never read as one of the report's tables
        if not t.number:
            self.table_count += 1
        number = t.number or f"S{self.table_count}"
        label = "" if number == "—" else f"Table {_esc(number)}. "  # "—": a table quoted from a document
        out = ["<table>", f"<caption>{label}{_esc(t.caption)}</caption>", "<thead><tr>"]
        out += [f"<th>{_esc(h)}</th>" for h in t.header]
        out.append("</tr></thead><tbody>")
        for row in t.rows:
            out.append("<tr>" + "".join(f"<td{_verdict_class(str(c))}>{_inline(c)}</td>" for c in row) + "</tr>")
        out.append("</tbody></table>")
        return "\n".join(out)

    def figure(self, f: Figure) -> str:
        """A numbered figure reads "Figure 12. caption"; an unnumbered one shows its caption alone."""
        anchor = _anchor(f"figure-{f.number}" if f.number else "figure-unnumbered", self.anchors)
        label = f"<b>Figure {_esc(f.number)}.</b> " if f.number else ""
        alt = (f"Figure {f.number}. " if f.number else "") + str(f.caption)
        return (f'<figure id="{anchor}"><img src="{_data_uri(Path(f.path))}" alt="{_esc(alt)}">'
                f"<figcaption>{label}{_inline(f.caption)}</figcaption></figure>")

    def page(self, p: Page) -> str:
        """A link to a page beside the report (relative, so it works offline with the folder), and the page
        itself in a sandboxed frame when it is embedded."""
        link = f'<p class="page-link"><a href="{_esc(p.href)}">{_esc(p.caption)}</a></p>'
        if not p.embed:
            return link
        doc = current_path(p.path).read_text(encoding="utf-8")
        return (link + f'<iframe class="embedded-page" title="{_esc(p.caption)}" sandbox="allow-scripts" '
                f'srcdoc="{_esc(doc)}"></iframe>')

    def section(self, s: Section, level: int, anchor: str) -> str:
        if s.anchor:
            anchor = s.anchor
            self.anchors.add(anchor)
        out = [f'<section id="{anchor}">', f"<h{level}>{_esc(s.title)}</h{level}>"]
        out += [f"<p>{_inline(p)}</p>" for p in s.paragraphs]
        out += [self.table(t) for t in s.tables]
        out += [self.figure(f) for f in s.figures]
        out += [self.page(p) for p in s.pages]
        for sub in s.subsections:
            out.append(self.section(sub, min(level + 1, 6), _anchor(sub.title, self.anchors)))
        out.append("</section>")
        return "\n".join(out)


def render_html(sections: list[Section], title: str, intro: list[str] | None = None) -> str:
    """The whole HTML document for ``sections`` (a string; images read from their paths and embedded).

    Parameters
    ----------
    sections : list of Section
        Rendered in order, each with its subsections.
    title : str
        Document title (``<title>`` and the top heading).
    intro : list of str, optional
        Paragraphs before the contents list.
    """
    r = _Renderer()
    anchors = [s.anchor or _anchor(s.title, r.anchors) for s in sections]
    body = [r.section(s, 2, a) for s, a in zip(sections, anchors)]
    toc = "".join(f'<li><a href="#{a}">{_esc(s.title)}</a></li>' for s, a in zip(sections, anchors))
    head = (f'<!DOCTYPE html>\n<html lang="en">\n<head>\n<meta charset="utf-8">\n'
            f'<meta name="viewport" content="width=device-width, initial-scale=1">\n<title>{_esc(title)}</title>\n'
            f"<style>{_STYLE}</style>\n</head>\n<body>\n<h1>{_esc(title)}</h1>\n")
    intro_html = "".join(f"<p>{_inline(p)}</p>\n" for p in (intro or []))
    nav = f"<nav><h2>Contents</h2><ol>{toc}</ol></nav>\n"
    return head + intro_html + nav + "\n".join(body) + "\n</body>\n</html>\n"


def write_html(path, sections: list[Section], title: str, intro: list[str] | None = None) -> Path:
    """Render ``sections`` and write the file atomically; returns its path."""
    path = Path(path)
    atomic_write_text(path, render_html(sections, title, intro))
    return path
