"""The shared run loop with a toy simulation: outputs, diagnostics, resume, in-memory mode."""

from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from hydrotools.errors import DataFileError, InputError
from hydrotools.io import open_dataset, write_dataset
from hydrotools.runloop import DiagnosticsLayout, OutputFormat, run_loop

DT = 0.03  # steps of y' = -y; the output times cut the last step of each interval


class Decay:
    """y' = -y with explicit Euler steps of at most DT; ``fail_after`` raises mid-run."""

    def __init__(self, output=None, last_row=None, fail_after=np.inf):
        self.y = 1.0 if output is None else float(output["y"].values[0])
        self.time = 0.0 if output is None else float(output["time"].values[0])
        self.last_row = last_row
        self.fail_after = fail_after

    def start_row(self):
        return {"time": self.time, "y": self.y, "dt": 0.0}

    def advance(self, t_target, on_step):
        while self.time < t_target:
            dt = min(DT, t_target - self.time)
            if self.time + dt > self.fail_after:
                raise RuntimeError("crash")
            self.y -= self.y * dt
            self.time = t_target if dt == t_target - self.time else self.time + dt
            on_step({"time": self.time, "y": self.y, "dt": dt})

    def output(self):
        return xr.Dataset(
            {"y": ("time", [self.y], {"units": "1", "long_name": "y"})},
            coords={"time": ("time", [self.time], {"units": "s", "long_name": "time"})},
        )


def _write(ds, path: Path):
    return write_dataset(ds, path, parameters={})


FORMAT = OutputFormat(
    name="out_{:02d}.nc",
    glob="out_*.nc",
    noun="output",
    count_key="n_out",
    write=_write,
    read=open_dataset,
    time=lambda ds: float(ds["time"].values[0]),
)
LAYOUT = DiagnosticsLayout(
    units={"y": "1", "dt": "s"}, time_units="s", long_names={"y": "the solution"}, attrs={"a": 1}
)
TIMES = np.array([0.1, 0.2, 0.3, 0.4])


def loop(out=None, times=TIMES, resume=False, **kw):
    return run_loop(
        lambda o, row: Decay(o, row, **kw), times, FORMAT, LAYOUT, out, resume=resume,
        parameters={"n": 4},
    )  # fmt: skip


def test_outputs_and_diagnostics_on_disk(tmp_path):
    calls = []
    r = run_loop(
        lambda o, row: Decay(o, row), TIMES, FORMAT, LAYOUT, tmp_path, parameters={"n": 4},
        command="toy", progress=lambda *a: calls.append(a),
    )  # fmt: skip
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "diagnostics.nc", "out_00.nc", "out_01.nc", "out_02.nc", "out_03.nc",
    ]  # fmt: skip
    assert r.outputs == []
    assert [float(open_dataset(f)["time"][0]) for f in sorted(tmp_path.glob("out_*"))] == list(
        TIMES
    )
    d = open_dataset(tmp_path / "diagnostics.nc")
    # one row for the start, one per step (4 per interval of 0.1: 0.03 x 3 + 0.01)
    assert d.sizes["time"] == 1 + 4 * 4 == r.steps + 1
    assert d["y"].attrs == {"long_name": "the solution", "units": "1"}
    assert d["dt"].attrs["long_name"] == "dt" and d["time"].attrs["units"] == "s"
    assert d.attrs["a"] == 1 and d.attrs["command"] == "toy"
    xr.testing.assert_identical(d.drop_attrs(deep=False), r.diagnostics.drop_attrs(deep=False))
    assert [c[0] for c in calls] == list(range(1, 17))
    assert calls[-1][1] == 0.4 and calls[-1][2] == pytest.approx(0.01)
    assert d["y"].values[-1] == pytest.approx(np.prod([1 - 0.03] * 12 + [1 - 0.01] * 4))


def test_in_memory_mode_writes_nothing_and_returns_the_same_outputs(tmp_path, monkeypatch):
    on_disk = loop(tmp_path / "run")
    (tmp_path / "cwd").mkdir()
    monkeypatch.chdir(tmp_path / "cwd")
    in_memory = loop(None)
    assert not any((tmp_path / "cwd").iterdir())
    assert len(in_memory.outputs) == 4
    for ds, f in zip(in_memory.outputs, sorted((tmp_path / "run").glob("out_*")), strict=True):
        xr.testing.assert_identical(ds, open_dataset(f).drop_attrs(deep=False))
    xr.testing.assert_identical(in_memory.diagnostics, on_disk.diagnostics)


def test_resume_after_a_crash_matches_the_uninterrupted_run(tmp_path):
    full = loop(tmp_path / "full")
    part = tmp_path / "part"
    with pytest.raises(RuntimeError, match="crash"):
        loop(part, fail_after=0.25)  # outputs 0 and 1 written, steps up to 0.24 lost
    assert len(list(part.glob("out_*"))) == 2
    # the diagnostics were written with the last output: they stop at its time
    assert float(open_dataset(part / "diagnostics.nc")["time"][-1]) == 0.2
    resumed = loop(part, resume=True)
    assert resumed.steps == full.steps
    xr.testing.assert_identical(resumed.diagnostics, full.diagnostics)
    for a, b in zip(sorted(part.glob("out_*")), sorted((tmp_path / "full").glob("out_*")),
                    strict=True):  # fmt: skip
        xr.testing.assert_identical(
            open_dataset(a).drop_attrs(deep=False), open_dataset(b).drop_attrs(deep=False)
        )


def test_resume_cuts_diagnostics_beyond_the_last_output(tmp_path):
    loop(tmp_path, times=TIMES[:2])
    # a later crash could have left rows past the last output: they are dropped
    d = open_dataset(tmp_path / "diagnostics.nc")
    extra = d.isel(time=[-1]).assign_coords(time=[0.25])
    write_dataset(xr.concat([d, extra], "time"), tmp_path / "diagnostics.nc", parameters={},
                  force=True)  # fmt: skip
    resumed = loop(tmp_path, resume=True)
    np.testing.assert_array_equal(resumed.diagnostics["time"], loop(None).diagnostics["time"])


def test_resume_gets_the_last_row(tmp_path):
    loop(tmp_path, times=TIMES[:2])
    seen = []
    run_loop(
        lambda o, row: seen.append(row) or Decay(o, row), TIMES, FORMAT, LAYOUT, tmp_path,
        resume=True, parameters={},
    )  # fmt: skip
    assert seen[0]["time"] == 0.2 and seen[0]["dt"] == pytest.approx(0.01)
    (tmp_path / "diagnostics.nc").unlink()  # without diagnostics: no row, a fresh start row
    for f in sorted(tmp_path.glob("out_*"))[2:]:
        f.unlink()
    seen.clear()
    r = run_loop(
        lambda o, row: seen.append(row) or Decay(o, row), TIMES, FORMAT, LAYOUT, tmp_path,
        resume=True, parameters={},
    )  # fmt: skip
    assert seen == [None] and float(r.diagnostics["time"][0]) == 0.2


def test_resume_refuses_changed_output_times(tmp_path):
    loop(tmp_path, times=TIMES[:2])
    with pytest.raises(InputError, match=r"out_01.nc is at t = 0.2, but the config puts output 1 "
                       r"at t = 0.3; keep t_end / n_out so that the earlier output times"):  # fmt: skip
        loop(tmp_path, times=TIMES + 0.1, resume=True)
    with pytest.raises(InputError, match="output 1 at t = nowhere"):
        loop(tmp_path, times=TIMES[:1], resume=True)


def test_resume_needs_outputs_and_a_folder(tmp_path):
    with pytest.raises(DataFileError, match="--resume: no output in"):
        loop(tmp_path, resume=True)
    with pytest.raises(InputError, match="resume needs an output folder"):
        loop(None, resume=True)
