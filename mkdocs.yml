# The documentation site: `make docs` builds it offline into site/ (mkdocs build --strict).
site_name: warehouse-ops
site_description: A SimPy discrete-event warehouse simulator with A* baselines, learned policies and KPI reports.
docs_dir: docs
site_dir: site
use_directory_urls: false   # the built pages open from the file system as they are
exclude_docs: |
  hooks/
  screenshots.py
hooks:
  - docs/hooks/reference.py  # the generated tables: scenario keys, limits, events, KPIs

theme:
  name: material
  font: false                # no web fonts: the site needs no network
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
extra:
  generator: false           # no "Made with" link

validation:                  # --strict turns each of these into a failure
  nav:
    omitted_files: warn
    not_found: warn
  links:
    not_found: warn
    anchors: warn            # a link to a heading that does not exist
    absolute_links: warn
    unrecognized_links: warn

markdown_extensions:
  - admonition
  - attr_list
  - tables
  - toc:
      permalink: true
  - pymdownx.highlight
  - pymdownx.superfences
  - pymdownx.snippets:
      base_path: ["."]
      check_paths: true      # a snippet of README.md that is gone fails the build

nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Scenarios:
      - Scenario files: scenarios.md
      - Scenario reference: scenario-reference.md
      - How a run works: simulation.md
  - Events and KPIs: events-kpis.md
  - Policies: policies.md
  - Learning:
      - Overview: learning/index.md
      - Navigation DQN: learning/nav-dqn.md
      - Routing dqn: learning/routing-dqn.md
      - Per-robot Q-tables: learning/qtables.md
      - Max-space Q-table: learning/maxspace-q.md
  - Compare and statistics: compare.md
  - Sweeps: sweeps.md
  - Benchmarks: benchmarks.md
  - LoRR instances: lorr.md
  - Output files and limits: outputs.md
  - Extending: extending.md
  - Tests and data: development.md
