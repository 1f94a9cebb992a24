# conda env create -f environment.yml && conda activate stlreach-lite
# The same pinned packages as `make test` / `make reproduce`, installed by pip inside conda.
name: stlreach-lite
channels:
  - conda-forge
dependencies:
  - python=3.11
  - pip
  - pip:
      - -r requirements-lock.txt
      - -e .
