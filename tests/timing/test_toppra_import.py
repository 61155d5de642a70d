import subprocess
import sys

PROBE = """
import sys
import graspplan.timing.toppra_timing
loaded = "matplotlib" in sys.modules or "matplotlib.pyplot" in sys.modules
import matplotlib.pyplot as plt
import toppra.algorithm.algorithm as algorithm
import toppra.parametrizer as parametrizer
print(loaded, algorithm.plt.plot is plt.plot, parametrizer.plt.figure is plt.figure, type(plt).__name__)
"""


def test_toppra_is_imported_without_matplotlib_and_its_plots_still_reach_pyplot():
    """In a fresh interpreter: the timing module leaves matplotlib unloaded; once something
    imports pyplot for real, toppra's own ``plt`` reads the same functions."""
    out = subprocess.run([sys.executable, "-c", PROBE], capture_output=True, text=True, check=True).stdout.split()
    assert out == ["False", "True", "True", "module"]
