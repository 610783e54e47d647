# The documentation site: `pip install ".[docs]" && mkdocs build --strict` builds it into
# site/; `mkdocs serve` serves it at http://127.0.0.1:8000 while you edit.
# Generated at build time (docs/gen_pages.py, never committed): the API reference from
# the docstrings, the CLI reference from argparse, the executed examples and the
# reproduce summary. --strict turns every warning (a broken link, an API name that does
# not resolve, an example that raises) into a failed build.
site_name: tavc-sched
site_description: Scheduling with interaction effects, robot simulation and games for task allocation through vacancy chains
docs_dir: docs
site_dir: site
strict: true
use_directory_urls: false

theme:
  name: material
  features:
    - navigation.sections
    - navigation.indexes
    - search.highlight
    - content.code.copy

exclude_docs: |
  /gen_pages.py
  /api_plan.py
  /check_site.py
  /griffe_roles.py
  /site_hooks.py

# SUMMARY.md is read for the navigation, then not built; the notebooks' prompts and copy
# buttons are kept out of the search index (docs/site_hooks.py).
hooks:
  - docs/site_hooks.py

validation:
  links:
    not_found: warn
    absolute_links: warn
    unrecognized_links: warn
    anchors: warn
  nav:
    omitted_files: warn
    not_found: warn

markdown_extensions:
  - admonition
  - attr_list
  - tables
  - toc:
      permalink: true
  - pymdownx.superfences
  - pymdownx.highlight
  - pymdownx.arithmatex:
      generic: true

plugins:
  - search
  - gen-files:
      scripts:
        - docs/gen_pages.py
  - literate-nav:
      nav_file: SUMMARY.md
  - mkdocs-jupyter:
      include: ["examples/*.py"]
      execute: true
      allow_errors: false
      include_source: true
      kernel_name: python3
      # Its cache is keyed by the notebook's text only: a change to the toolkit would
      # leave a page showing what the old code printed.
      cache: false
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          options:
            docstring_style: numpy
            # The docstrings' Sphinx roles (:func:`x`, :class:`~.runner.x`) as autorefs
            # cross-references ([`x`][tavc_sched.pkg.mod.x]), resolved against the
            # docstring's module and its imports; a doctest outside an Examples section
            # as a pycon code block (docs/griffe_roles.py). A reference that resolves to
            # nothing fails the strict build; another project's name (numpy...) stays
            # inline code, as the build has no network for its objects.inv.
            extensions:
              - docs/griffe_roles.py:SphinxRoles
            show_root_heading: true
            show_source: false
            show_signature_annotations: true
            separate_signature: true
            members_order: source
            filters: ["!^_"]
            heading_level: 2
