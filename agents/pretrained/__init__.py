"""The shipped agents and the benchmark's committed results: this folder (``PRETRAINED``)."""
from pathlib import Path

#: the folder of the shipped zips, their JSON records, the benchmark CSV and the evaluations
PRETRAINED = Path(__file__).resolve().parent
