"""The CLI on a shared machine and under careless use (issue 19): light --help, --threads on
every command, outputs that cannot be written refused before the work, Ctrl-C.

Costs about 30 s: subprocesses (the import check, one interrupted `cooling table`) and a few
small commands.
"""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import click
import numba
import pytest
from click.testing import CliRunner

from hydrotools import interrupt
from hydrotools.cli import main
from hydrotools.cli.compare import METHODS, PROBLEMS
from hydrotools.cli.sph import PROBLEMS as SPH_PROBLEMS
from hydrotools.io import open_dataset, write_dataset
from tests.post.helpers import lattice_snapshot

ROOT = Path(__file__).parents[1]
HEAVY = {"numba", "scipy", "xarray", "dask", "matplotlib"}
linux_only = pytest.mark.skipif(not Path("/proc/self").exists(), reason="needs /proc and /sys")


def run(*args):
    return CliRunner().invoke(main, [str(a) for a in args], catch_exceptions=False)


def command_paths(group=main, prefix=()):
    for name, cmd in group.commands.items():
        if isinstance(cmd, click.Group):
            yield from command_paths(cmd, (*prefix, name))
        else:
            yield (*prefix, name)


def one_line_exit_2(r, *fragments):
    assert r.exit_code == 2, r.output
    assert len(r.output.strip().splitlines()) == 1 and "Traceback" not in r.output, r.output
    for text in fragments:
        assert text in r.output, r.output


# -- --help is light ---------------------------------------------------------------------


def test_help_of_every_command_imports_no_heavy_module():
    """`hydrotools --help` and every command's --help load none of numba, scipy, xarray, dask
    and matplotlib (each took seconds to import on a loaded machine)."""
    paths = [(), *((*p,) for p in command_paths())]
    code = f"""
import sys
from hydrotools.cli import main
for path in {paths!r}:
    code = main.main([*path, "--help"], standalone_mode=False)
    assert code == 0, path
print(sorted(m for m in sys.modules if m.split(".")[0] in {HEAVY!r}))
"""
    r = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=False, cwd=ROOT
    )
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip().splitlines()[-1] == "[]"


def test_the_cli_names_the_same_problems_as_the_library():
    """The choices named in the CLI (so that --help need not import the solvers)."""
    import hydrotools.compare
    import hydrotools.sph.diagnostics

    assert SPH_PROBLEMS == hydrotools.sph.diagnostics.PROBLEMS
    assert (METHODS, PROBLEMS) == (hydrotools.compare.METHODS, hydrotools.compare.PROBLEMS)


# -- --threads ----------------------------------------------------------------------------


@pytest.mark.parametrize("path", list(command_paths()))
def test_every_command_takes_threads(path):
    r = run(*path, "--help")
    assert r.exit_code == 0 and "--threads N" in r.output


def test_threads_sets_numba_threads_and_bad_values_exit_2():
    """--threads N reaches numba (checked in a process with two numba threads, whatever the
    CPUs); out-of-range values exit 2 with one line."""
    code = """
import numba
from hydrotools.cli import main
args = ["cooling", "rate", "--T", "1e5", "--nH", "1"]
main.main(args, standalone_mode=False)
print("default", numba.get_num_threads())
main.main([*args, "--threads", "1"], standalone_mode=False)
print("--threads 1", numba.get_num_threads())
"""
    env = {**os.environ, "NUMBA_NUM_THREADS": "2"}
    r = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, env=env, check=False
    )
    assert r.returncode == 0, r.stderr
    lines = [line for line in r.stdout.splitlines() if "default" in line or "--threads" in line]
    assert lines == ["default 2", "--threads 1 1"]
    for bad in ("0", "-1", "two"):
        r = run("cooling", "rate", "--T", "1e5", "--nH", "1", "--threads", bad)
        assert r.exit_code == 2 and "--threads" in r.output
    most = numba.config.NUMBA_NUM_THREADS
    r = run("cooling", "rate", "--T", "1e5", "--nH", "1", "--threads", most + 1)
    one_line_exit_2(r, f"--threads {most + 1}", f"between 1 and {most}", "NUMBA_NUM_THREADS")


# -- outputs that cannot be written ---------------------------------------------------------


@pytest.fixture
def no_table(monkeypatch):
    """Fail the test if the cooling table is computed at all."""
    from hydrotools.cooling import tables

    def fail(*args, **kwargs):
        raise AssertionError("the table was computed before the output was checked")

    monkeypatch.setattr(tables, "build_table", fail)


@linux_only
@pytest.mark.parametrize("target", ["/sys/table.nc", "/proc/table.nc", "/proc/x/table.nc"])
def test_an_unwritable_output_fails_before_the_work(no_table, target):
    one_line_exit_2(run("cooling", "table", "-o", target), "cannot write into")


def test_an_output_under_a_file_fails_before_the_work(no_table, tmp_path):
    (tmp_path / "afile").write_text("x")
    r = run("cooling", "table", "-o", tmp_path / "afile" / "sub" / "table.nc")
    one_line_exit_2(r, "afile is a file, not a folder")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["afile"]


@linux_only
@pytest.mark.parametrize("command", ["sph", "grid"])
def test_a_run_folder_that_cannot_be_made(command, monkeypatch):
    one_line_exit_2(
        run(command, "run", ROOT / f"configs/{command}/sod1d.yaml", "-o", "/proc/run"),
        "cannot write into /proc/run",
    )


@linux_only
def test_figures_that_cannot_be_written_fail_before_any_output(tmp_path):
    snap = lattice_snapshot(tmp_path / "snap.hdf5", n=8)
    out = tmp_path / "map.nc"
    one_line_exit_2(
        run("post", "map", snap, "-o", out, "--png", "/proc/map.png"), "cannot write into /proc"
    )
    one_line_exit_2(
        run("cooling", "evolve", "-o", tmp_path / "e.nc", "--png", "/proc/e.png"),
        "cannot write into /proc",
    )
    one_line_exit_2(
        run("sph", "compare", snap, "--problem", "sod", "--png", "/proc/c.png"),
        "cannot write into /proc",
    )
    assert sorted(p.name for p in tmp_path.iterdir()) == ["snap.hdf5"]


# -- Ctrl-C ---------------------------------------------------------------------------------


def test_an_interrupt_exits_130_with_one_line(tmp_path, monkeypatch):
    from hydrotools.cooling import tables

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(tables, "build_table", interrupted)
    r = CliRunner().invoke(main, ["cooling", "table", "-o", str(tmp_path / "t.nc")])
    assert r.exit_code == 130
    assert r.output.strip() == "Interrupted: outputs being written were discarded."
    assert list(tmp_path.iterdir()) == []


def test_a_swallowed_interrupt_still_stops_the_write(tmp_path, monkeypatch):
    """A SIGINT whose KeyboardInterrupt was swallowed ("Exception ignored in ...") still keeps
    the output from replacing its target: atomic_path checks for it before the rename."""
    import xarray as xr

    target = tmp_path / "t.nc"
    target.write_text("previous output")
    monkeypatch.setattr(interrupt, "_pending", False)
    try:
        interrupt._on_sigint(signal.SIGINT, None)
    except KeyboardInterrupt:
        pass  # what a finaliser or a C callback does with it
    ds = xr.Dataset({"a": ("x", [1.0], {"units": "1", "long_name": "a"})})
    ds["x"] = ("x", [0.0], {"units": "1", "long_name": "x"})
    with pytest.raises(KeyboardInterrupt):
        write_dataset(ds, target, parameters={}, force=True)
    assert target.read_text() == "previous output"
    assert [p.name for p in tmp_path.iterdir()] == ["t.nc"]
    monkeypatch.setattr(interrupt, "_pending", False)
    write_dataset(ds, target, parameters={}, force=True)  # without a pending interrupt
    assert float(open_dataset(target)["a"][0]) == 1.0


@pytest.mark.skipif(sys.platform == "win32", reason="POSIX signals")
def test_ctrl_c_during_cooling_table(tmp_path):
    """SIGINT while `cooling table` computes: exit 130, one line, the previous output intact,
    no temporary file left, no "Exception ignored" noise."""
    target = tmp_path / "table.nc"
    target.write_text("previous output")
    env = {**os.environ, "NUMBA_NUM_THREADS": "1"}
    cmd = [sys.executable, "-m", "hydrotools", "cooling", "table", "-o", str(target), "--force"]
    cmd += ["--set", "table.grid.T_step_dex=0.0005"]  # long enough to be interrupted
    proc = subprocess.Popen(
        cmd,
        stderr=subprocess.PIPE,
        stdout=subprocess.PIPE,
        text=True,
        env=env,
        cwd=tmp_path,
        # a child of a background job would inherit an ignored SIGINT
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    first = proc.stderr.readline()  # the first progress line: the table is being computed
    assert first.startswith("cooling table: "), first
    time.sleep(0.5)
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, (out, err)
    assert err.strip().splitlines()[-1] == "Interrupted: outputs being written were discarded."
    assert "Traceback" not in err and "Exception ignored" not in err, err
    assert "wrote" not in out
    assert target.read_text() == "previous output"
    assert [p.name for p in tmp_path.iterdir()] == ["table.nc"]
