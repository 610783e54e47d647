"""MkDocs hooks of the site (``mkdocs.yml``'s ``hooks:``; they run after the plugins).

* **No ``SUMMARY.html``:** literate-nav reads the navigation from ``SUMMARY.md``
  (written by ``gen_pages.py``) when the files are collected, then leaves the file to be
  built as a page of its own, reachable from nowhere. It is excluded once read.
* **Notebook pages searched for their text, not their chrome:** mkdocs-jupyter's
  cells carry a prompt (``In [4]:``), a copy button (its hidden ``Copied!`` notice) and
  a hidden copy of the cell's source for that button, which the search index took in
  before every cell ("In [4]: Copied! <source> <source>"). Each gets Material's
  ``data-search-exclude`` attribute: the page shows them as before, the index skips them.
"""

from __future__ import annotations

import re
from typing import Any

from mkdocs.structure.files import Files, InclusionLevel

#: The nav file literate-nav reads (mkdocs.yml's ``nav_file``).
NAV_FILE = "SUMMARY.md"
#: The classes of mkdocs-jupyter's elements the search must skip.
NOISE = ("jp-InputPrompt", "jp-OutputPrompt", "zeroclipboard-container", "clipboard-copy-txt")
#: An opening tag whose class attribute has one of them.
NOISY_TAG = re.compile(
    r"<(?P<tag>[a-zA-Z][\w-]*)(?P<before>[^>]*?)\sclass=\"(?P<cls>[^\"]*\b(?:"
    + "|".join(map(re.escape, NOISE)) + r")\b[^\"]*)\"")


def exclude_from_search(html: str) -> str:
    """``html`` with ``data-search-exclude`` on each notebook prompt and copy button.

    >>> exclude_from_search('<div class="jp-InputPrompt jp-InputArea-prompt">In [1]:</div>')
    '<div data-search-exclude class="jp-InputPrompt jp-InputArea-prompt">In [1]:</div>'
    >>> exclude_from_search('<div class="jp-Cell">x</div>')
    '<div class="jp-Cell">x</div>'
    """
    return NOISY_TAG.sub(
        lambda m: f"<{m['tag']}{m['before']} data-search-exclude class=\"{m['cls']}\"", html)


def on_files(files: Files, **kwargs: Any) -> Files:
    nav = files.get_file_from_path(NAV_FILE)
    if nav is not None:
        nav.inclusion = InclusionLevel.EXCLUDED
    return files


def on_page_content(html: str, page: Any, **kwargs: Any) -> str:
    if "jupyter-wrapper" in html:  # a page mkdocs-jupyter rendered from a notebook
        return exclude_from_search(html)
    return html
