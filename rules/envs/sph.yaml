# Software of every rule (snakemake --sdm conda); the project root is put on sys.path by
# rules/scripts/script_job.py, so sph, reference and analysis need not be installed.
channels:
  - conda-forge
dependencies:
  - python >=3.11
  - numpy >=1.26
  - numba >=0.59
  - scipy >=1.11
  - pandas >=2.0
  - matplotlib >=3.8
  - pyyaml >=6.0
  - jinja2 >=3.1
  - scikit-fem >=9.0
  - py-pde >=0.37
