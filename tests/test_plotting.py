"""The matplotlib backend: the library leaves it alone, the command line picks Agg."""

import os
import subprocess
import sys


def test_the_cli_picks_agg_and_the_library_keeps_the_users_backend(tmp_path):
    """Without a display or MPLBACKEND, importing the CLI makes figures go through Agg (and
    they are written); a backend the user chose survives importing :mod:`hydrotools.plotting`
    (it used to force Agg at import)."""
    png = tmp_path / "f.png"
    code = (
        "import hydrotools.cli, matplotlib, matplotlib.pyplot as plt; "
        f"plt.plot([0, 1]); plt.savefig({str(png)!r}); print(matplotlib.get_backend()); "
        "matplotlib.use('svg'); import hydrotools.plotting; print(matplotlib.get_backend())"
    )
    env = {k: v for k, v in os.environ.items() if k not in ("MPLBACKEND", "DISPLAY")}
    r = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, env=env, check=False
    )
    assert r.returncode == 0, r.stderr
    assert r.stdout.lower().split() == ["agg", "svg"]
    assert png.stat().st_size > 1000
