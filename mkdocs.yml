site_name: teleosand
site_description: Material-removal control for teleoperated robotic orbital sanding
copyright: Copyright &copy; 2026 the teleosand authors (MIT)
docs_dir: docs
site_dir: site
strict: true
exclude_docs: |
  /_griffe/
  /_surface_*.md
validation:  # with --strict, each of these fails the build
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn

theme:
  name: material
  font: false  # system fonts: the site loads nothing from Google when read
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
    - search.highlight
  palette:
    - scheme: default
      toggle:
        icon: material/brightness-7
        name: Dark mode
    - scheme: slate
      toggle:
        icon: material/brightness-4
        name: Light mode

markdown_extensions:
  - admonition
  - attr_list
  - tables
  - toc:
      permalink: true
  - pymdownx.highlight
  - pymdownx.superfences
  - pymdownx.snippets:
      check_paths: true

plugins:
  - search
  - autorefs
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [src]
          options:
            extensions:
              - docs/_griffe/sphinx_roles.py:SphinxRoles
            docstring_style: numpy
            docstring_section_style: table
            show_root_heading: true
            show_root_full_path: true
            show_source: false
            show_signature_annotations: true
            separate_signature: true
            signature_crossrefs: true
            merge_init_into_class: true
            members_order: source
            heading_level: 2
            summary: true

nav:
  - Home: index.md
  - Installation and extras: install.md
  - Guide:
      - The removal law: removal-law.md
      - A tilted pad, moments and lift-off: tilt.md
      - Other tools: tools.md
      - Sandpaper wear: wear.md
      - Simulator and Table 4.1: simulator.md
      - Measured coupons beside the simulation: measurements.md
      - Cycle time and the Pareto front: cycle-time.md
      - Sanding to the surface: sanding-to-surface.md
      - Calibrating the Preston coefficient: calibration.md
      - Parameter sweeps: sweep.md
      - Teleoperation controller: controller.md
      - Devices and the gamepad: devices.md
      - ROS integration: ros.md
      - ROS 2 over DDS: ros2.md
      - Virtual environment and experiments: virtual.md
      - Scans and curvature: scans.md
      - From a scan to a sanded part: registration.md
      - Files and parameters: files.md
      - Command line: cli.md
      - Errors and exit codes: errors.md
      - Development: development.md
  - API reference:
      - api/index.md
      - teleosand.removal: api/removal.md
      - teleosand.parts: api/parts.md
      - teleosand.sim: api/sim.md
      - teleosand.control: api/control.md
      - teleosand.geometry: api/geometry.md
      - teleosand.files: api/files.md
      - teleosand.devices: api/devices.md
      - teleosand.teleop: api/teleop.md
      - teleosand.experiments: api/experiments.md
      - teleosand.virtual: api/virtual.md
      - teleosand.ros: api/ros.md
      - teleosand.ros2: api/ros2.md
      - teleosand.errors: api/errors.md
      - teleosand.cli: api/cli.md
  - Changelog: changelog.md
