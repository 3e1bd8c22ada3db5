"""Design sweeps: the grid (``grid``), where points run (``executors``), what is kept and
resumed (``store``), and the run with its summary (``run``)."""
from .grid import Axis, Point, chains, points, serpentine
from .run import INTERRUPT_AFTER, STRATEGIES, SweepResult, radius_ratios, run, summary, table, time_ratios
from .store import CSV_NAME, JSON_NAME, TIMING_COLUMNS, WARM_DIR, read_csv

__all__ = ["Axis", "Point", "chains", "points", "serpentine", "SweepResult", "radius_ratios",
           "time_ratios", "run", "INTERRUPT_AFTER", "STRATEGIES", "summary", "table", "CSV_NAME", "JSON_NAME",
           "TIMING_COLUMNS", "WARM_DIR", "read_csv"]
