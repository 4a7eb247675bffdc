site_name: aero_pin
site_description: Analysis toolkit for aerial manipulators
docs_dir: docs
strict: true
exclude_docs: |
  hooks.py
nav:
  - Home: index.md
  - Getting started: getting-started.md
  - The studies and commands: studies.md
  - From Python: from-python.md
  - Tutorials:
      - Your own robot: tutorials/own-robot.md
      - Your own controller: tutorials/own-controller.md
      - A sweep on a Dask cluster: tutorials/dask-sweep.md
      - Reading a result in Python: tutorials/reading-results.md
      - Your controller on a real vehicle: tutorials/real-vehicle.md
  - Model conventions: conventions.md
  - Design notes: design.md
  - Rotor loss and allocation: allocation.md
  - CLI reference: cli.md
  - API reference: api.md
  - Trust boundaries: trust.md
  - Layout: layout.md
  - Speed: speed.md
hooks:
  - docs/hooks.py
plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          options:
            docstring_style: google
            docstring_options:
              # the docstrings group parameters ("plant, controller, observer: ...") and give
              # their types in the signature, which griffe's Google parser would warn about
              warn_unknown_params: false
              warn_missing_types: false
            show_source: false
            show_root_heading: true
            show_root_full_path: true
            members_order: source
            filters: ["!^_"]
            heading_level: 2
validation:
  omitted_files: info  # a page of the notes may stand outside the navigation
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
