"""Check the built documentation site (``mkdocs build --strict`` first).

1. **The API reference is complete:** every name in the ``__all__`` of every public
   module of the five packages is in the site's inventory (``site/objects.inv``, which
   mkdocstrings writes for each object it rendered).
2. **In a real browser** (Playwright driving the system's Chromium, headless): the
   landing page, an API page and an example page load with their figures, and the
   search box finds a known API name. A screenshot of each is saved in ``--shots``.
3. **The API pages read as a reference** (same browser): on ``api/games/index.html``
   the module's ``>>>`` example is a code block (``pre > code``, no ``blockquote``),
   and the docstrings' cross-references are ``<a class="autorefs">`` links to other
   API entries: their number on a few API pages is printed, and none is a failure.

Usage: ``python docs/check_site.py [--site site] [--shots site-check]``. Exit 0 when all
holds, 1 with the failures listed, 2 when the site is missing. Without a browser
(``--browser PATH``, default ``/usr/bin/chromium``; or no playwright) part 2 is skipped
with a message saying so, and exit 0 means part 1 held.
"""

from __future__ import annotations

import argparse
import contextlib
import functools
import http.server
import sys
import threading
import zlib
from collections.abc import Iterator
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from api_plan import exported_names  # noqa: E402

#: Pages the browser opens (relative to the site) and what each must show.
PAGES = {
    "index.html": "img",  # the landing page's three figures
    "api/scheduling/solvers.html": ".doc-object",  # rendered API objects
    "examples/03_scheduling_under_interference.html": ".jp-RenderedImage img",
}
#: What the search box is asked, and the page its results must offer.
SEARCH = ("choose_solver", "api/scheduling/solvers.html")
#: The API page whose module example must be a code block (screenshot: api-example.png).
EXAMPLE_PAGE = "api/games/index.html"
#: API pages whose cross-reference links are counted (docstrings' :func:`x` roles).
LINK_PAGES = ("api/games/index.html", "api/games/bimatrix.html", "api/scheduling/index.html",
              "api/model/index.html", "api/simulation/batch/runner.html")


def inventory(site: Path) -> set[str]:
    """The object names in a Sphinx inventory (version 2: four text lines, then zlib)."""
    raw = (site / "objects.inv").read_bytes()
    body = raw.split(b"\n", 4)[4]
    lines = zlib.decompress(body).decode("utf-8").splitlines()
    return {line.split(" ", 1)[0] for line in lines if line.strip()}


def missing_api_names(site: Path) -> list[str]:
    have = inventory(site)
    return sorted(name for name, where in exported_names().items() if where not in have)


@contextlib.contextmanager
def served(site: Path) -> Iterator[str]:
    """The site on a local HTTP server (the search runs in a web worker, which a
    ``file://`` page may not start)."""
    handler = functools.partial(_QuietHandler, directory=str(site))
    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    try:
        yield f"http://127.0.0.1:{server.server_address[1]}/"
    finally:
        server.shutdown()


class _QuietHandler(http.server.SimpleHTTPRequestHandler):
    def log_message(self, format: str, *args: object) -> None:  # noqa: A002 - the base's name
        pass


#: Chromium's flags on a machine without a network beyond the package registries:
#: without the background-networking ones it keeps trying to reach Google's hosts.
CHROMIUM_ARGS = ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                 "--disable-background-networking", "--disable-component-update",
                 "--disable-sync"]


#: The module docstring's example on an API page: code blocks and quotes in it, and the
#: text of the first code block.
EXAMPLE_JS = """() => {
  const doc = document.querySelector('.doc-module > .doc-contents');
  if (!doc) return null;
  const own = [...doc.children].filter(e => !e.classList.contains('doc-children'));
  const codes = own.flatMap(e => [...e.querySelectorAll('pre > code')]);
  const quotes = own.filter(e => e.matches('blockquote') || e.querySelector('blockquote'));
  return {codes: codes.length, quotes: quotes.length,
          first: codes.length ? codes[0].textContent : ''};
}"""
#: The cross-reference links of an API page that lead to another page of the API.
LINKS_JS = """() => [...document.querySelectorAll('.md-content a.autorefs')]
  .map(a => new URL(a.href, location.href))
  .filter(u => u.pathname.includes('/api/'))
  .map(u => u.pathname + u.hash)"""


def api_failures(page: object, base: str, shots: Path) -> list[str]:
    """Part 3 (see the module docstring) on an open Playwright page."""
    failures = []
    page.goto(base + EXAMPLE_PAGE)
    example = page.evaluate(EXAMPLE_JS)
    if example is None:
        failures.append(f"{EXAMPLE_PAGE}: no module docstring (.doc-module > .doc-contents)")
    else:
        if example["quotes"] or ">>>" not in example["first"]:
            failures.append(f"{EXAMPLE_PAGE}: the module example is not a code block "
                            f"({example['codes']} pre > code, {example['quotes']} blockquote)")
        print(f"{EXAMPLE_PAGE}: module example in {example['codes']} code block(s), "
              f"{example['quotes']} blockquote(s)")
    page.screenshot(path=str(shots / "api-example.png"), full_page=False)
    total = 0
    for path in LINK_PAGES:
        if not page.goto(base + path).ok:
            failures.append(f"{path}: not found")
            continue
        here = "/" + path
        links = [link for link in page.evaluate(LINKS_JS) if not link.startswith(here + "#")]
        print(f"{path}: {len(links)} cross-reference links to other API pages")
        total += len(links)
    print(f"cross-reference links to other API pages: {total} on {len(LINK_PAGES)} pages")
    if total == 0:
        failures.append("no docstring cross-reference is a link to another API page")
    return failures


def browser_failures(site: Path, browser: str, shots: Path) -> list[str]:
    from playwright.sync_api import sync_playwright

    failures = []
    shots.mkdir(parents=True, exist_ok=True)
    with served(site) as base, sync_playwright() as pw:
        chromium = pw.chromium.launch(executable_path=browser, headless=True,
                                      args=CHROMIUM_ARGS)
        page = chromium.new_page(viewport={"width": 1280, "height": 900})
        for path, selector in PAGES.items():
            response = page.goto(base + path)
            if response is None or not response.ok:
                failures.append(f"{path}: HTTP {None if response is None else response.status}")
                continue
            shown = page.locator(selector)
            if shown.count() == 0:
                failures.append(f"{path}: nothing matches {selector!r}")
            broken = page.evaluate("[...document.images].filter(i => i.complete && "
                                   "i.naturalWidth === 0).map(i => i.src)")
            failures += [f"{path}: image does not load: {src}" for src in broken]
            page.screenshot(path=str(shots / (path.replace("/", "_") + ".png")), full_page=False)
        query, expected = SEARCH
        page.goto(base + "index.html")
        page.locator("label.md-search__icon, .md-search__input").first.click()
        page.locator(".md-search__input").fill(query)
        results = page.locator(".md-search-result__item a")
        try:
            results.first.wait_for(timeout=15000)
        except Exception:  # playwright's TimeoutError
            failures.append(f"search for {query!r}: no results within 15 s")
        else:
            links = [results.nth(i).get_attribute("href") or "" for i in range(results.count())]
            if not any(expected in link for link in links):
                failures.append(f"search for {query!r}: no result on {expected} ({links[:5]})")
        page.screenshot(path=str(shots / "search.png"))
        failures += api_failures(page, base, shots)
        chromium.close()
    return failures


def parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(
        description=__doc__.splitlines()[0],
        epilog="Exit status: 0 when every check holds, 1 with the failures listed, 2 when "
               "the site is missing. Without the browser or playwright the browser checks "
               "are skipped, saying so.")
    ap.add_argument("--site", type=Path, default=Path("site"), metavar="DIR",
                    help="the built site, the output of mkdocs build --strict "
                         "(default: %(default)s)")
    ap.add_argument("--shots", type=Path, default=Path("site-check"), metavar="DIR",
                    help="where the browser check saves its screenshots, one PNG per page "
                         "checked; made if missing (default: %(default)s)")
    ap.add_argument("--browser", default="/usr/bin/chromium", metavar="PATH",
                    help="the Chromium executable Playwright drives headless; the browser "
                         "checks are skipped if there is none (default: %(default)s)")
    return ap


def main(argv: list[str] | None = None) -> int:
    args = parser().parse_args(argv)
    if not (args.site / "objects.inv").is_file():
        print(f"{args.site}: no built site here (run mkdocs build --strict)", file=sys.stderr)
        return 2
    failures = [f"API name not in the reference: {n}" for n in missing_api_names(args.site)]
    print(f"API reference: {len(exported_names())} exported names checked, "
          f"{len(failures)} missing")
    try:
        import playwright  # noqa: F401
    except ImportError:
        print("browser check skipped: playwright is not installed (pip install '.[docs]')")
    else:
        if Path(args.browser).is_file():
            found = browser_failures(args.site, args.browser, args.shots)
            print(f"browser check: {len(PAGES)} pages, a search and {len(LINK_PAGES)} API "
                  f"pages, {len(found)} failures; "
                  f"screenshots in {args.shots}/")
            failures += found
        else:
            print(f"browser check skipped: no browser at {args.browser} (on Debian: "
                  "apt-get install chromium)")
    for failure in failures:
        print("FAIL", failure)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
