# The software of every rule: the hab package itself (pyproject.toml pins what it needs, including
# torch==2.13.0). Used with `snakemake --sdm conda`; the default is the active .venv (`make install`).
channels:
  - conda-forge
  - nodefaults
dependencies:
  - python=3.11
  - pip
  - pip:
      - -e ../..
