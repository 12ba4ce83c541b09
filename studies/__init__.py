"""The project's studies: the paper's runs, the docs' measurements, the SDRE and suppression
cases, the robustness study, the learning curves and the benchmarks. Outside the installable
packages; run from the repository root as ``python -m studies.<name>`` (``studies/README.md``).
Each study computes and writes its data (``docs/data/*.json``, figures); the docs scripts
(``docs/_scripts/``) turn the data into pages."""
