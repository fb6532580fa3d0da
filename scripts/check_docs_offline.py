#!/usr/bin/env python3
"""Fail when a built documentation page would load anything from the network.

    python scripts/check_docs_offline.py build/docs        # scripts/build_docs runs it

The site must read the same offline as online: its maths (MathJax, served from ``_static``), its
styles, scripts, fonts and images are all files of the build. This check reads every ``.html``
page and every ``.css`` file under the folder and lists each remote URL (``http://``,
``https://`` or protocol-relative ``//host/...``) that a browser would *load* when it shows the
page:

- ``src`` / ``srcset`` of ``script``, ``img``, ``iframe``, ``embed``, ``source``, ``track``,
  ``audio``, ``video`` (and ``poster``), ``input type=image``; ``data`` of ``object``;
- ``href`` of ``link``, except the links a browser only offers to follow (``rel`` canonical,
  alternate, next, prev, ...);
- ``url(...)`` and ``@import`` in ``style`` attributes, ``<style>`` blocks and ``.css`` files
  (web fonts included).

Not loads, so not reported: ``<a href>`` (a link the reader may click: the gallery's and the
API pages' links to other sites), and text inside scripts (a URL in a script's code or licence
comment is not fetched because it is there). Exit status 1 with one line per remote load, 0
when there is none. Only the standard library: the tests import it without Sphinx.
"""

from __future__ import annotations

import re
import sys
from html.parser import HTMLParser
from pathlib import Path

#: ``rel`` values of a ``<link>`` that the browser does not fetch by itself
NAVIGATION_RELS = frozenset({"canonical", "alternate", "author", "license", "help", "next", "prev",
                             "previous", "search", "bookmark", "index", "top", "up", "first",
                             "last", "contents", "copyright", "glossary", "me"})
#: attributes whose URL the browser loads, per tag
LOADED = {
    "script": ("src",), "img": ("src", "srcset"), "iframe": ("src",), "frame": ("src",),
    "embed": ("src",), "source": ("src", "srcset"), "track": ("src",), "audio": ("src",),
    "video": ("src", "poster"), "object": ("data",),
}
_CSS_URL = re.compile(r"""url\(\s*(['"]?)([^'")\s]+)\1\s*\)|@import\s+(['"])([^'"]+)\3""",
                      re.IGNORECASE)


def is_remote(url: str) -> bool:
    """A URL the browser fetches from another host: ``http://``, ``https://`` or ``//host``."""
    u = url.strip().lower()
    return u.startswith(("http://", "https://", "//"))


def _srcset_urls(value: str) -> list[str]:
    return [part.strip().split()[0] for part in value.split(",") if part.strip()]


def css_remote_urls(css: str) -> list[str]:
    """The remote URLs in CSS text: ``url(...)`` (fonts, images) and ``@import``."""
    found = []
    for m in _CSS_URL.finditer(css):
        url = m.group(2) or m.group(4)
        if url and is_remote(url):
            found.append(url)
    return found


class _Loads(HTMLParser):
    def __init__(self):
        super().__init__(convert_charrefs=True)
        self.found: list[tuple[int, str, str]] = []  # (line, what, url)
        self._in_style = False

    def handle_starttag(self, tag, attrs):
        a = {k.lower(): (v or "") for k, v in attrs}
        line = self.getpos()[0]
        names = LOADED.get(tag, ())
        if tag == "input" and a.get("type", "").lower() == "image":
            names = ("src",)
        for name in names:
            if name not in a:
                continue
            urls = _srcset_urls(a[name]) if name == "srcset" else [a[name]]
            self.found += [(line, f"<{tag} {name}>", u) for u in urls if is_remote(u)]
        if tag == "link" and "href" in a:
            rels = set(a.get("rel", "").lower().split())
            if not rels or not rels <= NAVIGATION_RELS:
                if is_remote(a["href"]):
                    self.found.append((line, f"<link rel={a.get('rel', '')!r} href>", a["href"]))
        if "style" in a:
            self.found += [(line, f"<{tag} style> url", u) for u in css_remote_urls(a["style"])]
        if tag == "style":
            self._in_style = True

    def handle_startendtag(self, tag, attrs):
        self.handle_starttag(tag, attrs)
        if tag == "style":
            self._in_style = False

    def handle_endtag(self, tag):
        if tag == "style":
            self._in_style = False

    def handle_data(self, data):
        if self._in_style:
            line = self.getpos()[0]
            self.found += [(line, "<style> url", u) for u in css_remote_urls(data)]


def html_remote_loads(html: str) -> list[tuple[int, str, str]]:
    """Every remote URL a browser would load to show the page ``html``: (line, where, url)."""
    p = _Loads()
    p.feed(html)
    p.close()
    return p.found


def remote_loads(folder) -> list[str]:
    """One line ``file:line: where url`` per remote load in the pages and style sheets under
    ``folder``."""
    folder = Path(folder)
    out = []
    for f in sorted(folder.rglob("*")):
        if not f.is_file() or f.suffix.lower() not in (".html", ".htm", ".css"):
            continue
        text = f.read_text(encoding="utf-8", errors="replace")
        rel = f.relative_to(folder).as_posix()
        if f.suffix.lower() == ".css":
            hits = [(text.count("\n", 0, text.find(u)) + 1, "css url", u)
                    for u in css_remote_urls(text)]
        else:
            hits = html_remote_loads(text)
        out += [f"{rel}:{line}: {where} {url}" for line, where, url in hits]
    return out


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if len(argv) != 1 or not Path(argv[0]).is_dir():
        print("usage: check_docs_offline.py BUILT_SITE_FOLDER", file=sys.stderr)
        return 2
    found = remote_loads(argv[0])
    pages = sum(1 for f in Path(argv[0]).rglob("*.html"))
    if found:
        print(f"check_docs_offline: {len(found)} remote load(s) in {argv[0]} (the site must "
              "work offline):", file=sys.stderr)
        for line in found:
            print(f"  {line}", file=sys.stderr)
        return 1
    print(f"check_docs_offline: {pages} pages, no remote loads")
    return 0


if __name__ == "__main__":
    sys.exit(main())
