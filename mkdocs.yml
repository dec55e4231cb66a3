site_name: excavator_pin
site_description: Driving moments, power and energy of hydraulic excavators from a URDF, with Pinocchio
theme:
  name: material
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: google
            show_source: false
nav:
  - Home: index.md
  - API reference: api.md
