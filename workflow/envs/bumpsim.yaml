# Environment of every rule (`snakemake --sdm conda`); without --sdm conda the rules use the
# environment snakemake runs in (the project's venv, README.md). bumpsim is installed from this
# checkout; its dependencies and pins come from pyproject.toml.
channels:
  - conda-forge
  - nodefaults
dependencies:
  - python =3.11
  - pip
  - pip:
      - -e ../..
