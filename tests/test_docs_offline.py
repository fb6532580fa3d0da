"""The docs build's offline check (scripts/check_docs_offline.py, run by scripts/build_docs):
every remote load of a page is found, and links to click, local files and URLs in script text
are not reported."""

import importlib.util
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location("check_docs_offline",
                                               ROOT / "scripts" / "check_docs_offline.py")
C = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(C)

#: a page as Sphinx writes it with sphinx.ext.mathjax's default (MathJax from a CDN), plus one
#: remote load of every other kind; each line's URL names what it is
PAGE = """<!DOCTYPE html>
<html><head>
<meta charset="utf-8">
<link rel="stylesheet" type="text/css" href="_static/alabaster.css">
<link rel="stylesheet" href="https://example.org/remote-stylesheet.css">
<link rel="icon" href="//example.org/protocol-relative-icon.png">
<link rel="preconnect" href="https://fonts.example.org/preconnect">
<link rel="canonical" href="https://example.org/canonical-not-loaded.html">
<link rel="next" title="Next" href="https://example.org/next-not-loaded.html">
<script src="_static/documentation_options.js"></script>
<script defer="defer" src="https://cdn.jsdelivr.net/npm/mathjax@3/es5/tex-mml-chtml.js"></script>
<script>var u = "https://example.org/in-script-text-not-loaded.js";</script>
<style>
@import url("https://example.org/style-block-import.css");
body { background: url(_static/local.png); }
@font-face { font-family: X; src: url('https://example.org/style-block-font.woff2'); }
</style>
</head><body>
<a href="https://example.org/a-link-to-click-not-loaded.html">a link</a>
<img src="_images/local.png" alt="">
<img src="HTTPS://example.org/remote-image.png" alt="">
<img srcset="_images/a.png 1x, https://example.org/remote-srcset.png 2x">
<div style="background-image: url(http://example.org/inline-style.png)"></div>
<iframe src="https://example.org/remote-iframe.html"></iframe>
<video src="media/local.mp4" poster="https://example.org/remote-poster.png"></video>
<object data="https://example.org/remote-object.svg"></object>
<input type="image" src="https://example.org/remote-input.png">
<img src="data:image/png;base64,iVBORw0KGgo=" alt="">
</body></html>
"""

EXPECTED = {
    "https://example.org/remote-stylesheet.css", "//example.org/protocol-relative-icon.png",
    "https://fonts.example.org/preconnect",
    "https://cdn.jsdelivr.net/npm/mathjax@3/es5/tex-mml-chtml.js",
    "https://example.org/style-block-import.css", "https://example.org/style-block-font.woff2",
    "HTTPS://example.org/remote-image.png", "https://example.org/remote-srcset.png",
    "http://example.org/inline-style.png", "https://example.org/remote-iframe.html",
    "https://example.org/remote-poster.png", "https://example.org/remote-object.svg",
    "https://example.org/remote-input.png",
}


def test_every_remote_load_of_a_page_is_found_and_nothing_else():
    found = C.html_remote_loads(PAGE)
    urls = [u for _, _, u in found]
    assert sorted(urls) == sorted(EXPECTED)  # each once: no link to click, no local file
    lines = PAGE.splitlines()
    for line, _, url in found:  # the line numbers point at the tag
        assert url in lines[line - 1] or "style" in lines[line - 1], (line, url)


def test_css_files_and_the_command_line(tmp_path):
    site = tmp_path / "site"
    (site / "_static").mkdir(parents=True)
    (site / "index.html").write_text('<html><head><script src="_static/x.js"></script>'
                                     '</head><body><a href="https://example.org/">x</a></body>'
                                     '</html>')
    (site / "_static" / "x.js").write_text('var cdn = "https://cdn.example.org/x.js";')
    (site / "_static" / "theme.css").write_text('@font-face { src: url("fonts/local.woff2"); }\n')
    r = subprocess.run([sys.executable, str(ROOT / "scripts" / "check_docs_offline.py"),
                        str(site)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr  # a link to click and a URL in a script's text only
    assert "1 pages, no remote loads" in r.stdout
    (site / "_static" / "theme.css").write_text(
        '/* fonts */\n@import "https://fonts.example.org/css?family=Georgia";\n'
        'body { font: url( "https://fonts.example.org/g.woff2" ); }\n')
    (site / "sub").mkdir()
    (site / "sub" / "page.html").write_text(PAGE)
    r = subprocess.run([sys.executable, str(ROOT / "scripts" / "check_docs_offline.py"),
                        str(site)], capture_output=True, text=True)
    assert r.returncode == 1
    reported = [ln.strip() for ln in r.stderr.splitlines()[1:]]
    assert len(reported) == len(EXPECTED) + 2
    assert "_static/theme.css:2: css url https://fonts.example.org/css?family=Georgia" in reported
    assert "_static/theme.css:3: css url https://fonts.example.org/g.woff2" in reported
    assert any(ln.startswith("sub/page.html:") and "mathjax@3" in ln for ln in reported)
