"""toppra without matplotlib.pyplot imported: its plotting still works when asked for."""

from __future__ import annotations


def test_toppra_without_pyplot_still_plots_on_demand():
    import subprocess
    import sys

    code = (
        "import sys\n"
        "import retarget.timing\n"
        "before = 'matplotlib' in sys.modules\n"
        "import matplotlib\n"
        "matplotlib.use('Agg')\n"
        "import matplotlib.pyplot as plt\n"
        "import toppra.algorithm.algorithm as a\n"
        "print(before, a.plt.figure is plt.figure, type(sys.modules['matplotlib']).__name__)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["False", "True", "module"], out.stdout
