"""Output folders (issue 11, item 1): checked before the first case, written whole, never
mixed with an older run, nothing left by a failed start, unsafe names refused; exit codes."""

import json
import os

import pytest
from helpers import assert_one_line_error, run, two_case_study

from stewart_pin.outputs.export import OutputError, OutputFolder, safe_name

SHORT = two_case_study("short", 0.05)


def _study(tmp_path, text=SHORT, name="short.toml"):
    path = tmp_path / name
    path.write_text(text)
    return path


@pytest.mark.slow
def test_a_bad_output_path_fails_before_the_first_case(tmp_path):
    blocker = tmp_path / "taken"
    blocker.write_text("not a folder")
    for out in (blocker, blocker / "sub", tmp_path / ("x" * 300)):
        proc = run("simulate", _study(tmp_path), "--out", out, cwd=tmp_path)
        line = assert_one_line_error(proc, str(out)[:40])
        assert "case " not in proc.stderr  # no case ran (each finished case prints a line)
        assert "folder" in line
    assert blocker.read_text() == "not a folder"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["short.toml", "taken"]  # nothing left


@pytest.mark.slow
def test_a_rerun_replaces_the_old_folder_whole(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / "fig_from_an_older_run.png").write_bytes(b"old")
    proc = run("simulate", _study(tmp_path), "--out", out, "--quiet", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    names = {p.name for p in out.iterdir()}
    assert "fig_from_an_older_run.png" not in names and "metrics.csv" in names
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".sp-")]  # no leftovers
    provenance = json.loads((out / "study.json").read_text())
    assert provenance["interrupted"] is False and provenance["source"] == "short.toml"
    assert set(provenance["versions"]) >= {"stewart_pin", "pinocchio", "numpy", "control", "python"}


@pytest.mark.slow
def test_an_unsafe_study_name_is_refused(tmp_path):
    study = _study(tmp_path, SHORT.replace('name = "short"', 'name = "../../escape"'))
    work = tmp_path / "a" / "b"
    work.mkdir(parents=True)
    proc = run("simulate", study, cwd=work)
    assert_one_line_error(proc, "../../escape")
    assert not (tmp_path / "escape").exists() and not list(work.iterdir())
    for bad in ("../x", "a/b", ".hidden", "", "-x"):
        with pytest.raises(OutputError):
            safe_name(bad)
    assert safe_name("paper_press-down.v2") == "paper_press-down.v2"


def test_output_folder_commit_and_discard(tmp_path):
    folder = OutputFolder(tmp_path / "new" / "deeper" / "out")
    (folder.path / "a.txt").write_text("1")
    assert not (tmp_path / "new" / "deeper" / "out").exists()  # nothing visible until commit
    folder.commit()
    assert (tmp_path / "new" / "deeper" / "out" / "a.txt").read_text() == "1"
    failed = OutputFolder(tmp_path / "other" / "out")
    failed.discard()
    assert not (tmp_path / "other").exists()  # the parents it made are gone too


def test_an_interrupted_run_keeps_the_finished_cases_marked(tmp_path, monkeypatch):
    """Ctrl-C during the second case: the first case's outputs are written, marked."""
    from stewart_pin.cli.simulate import run_and_report
    from stewart_pin.studies import run as run_module
    from stewart_pin.studies.reader import load_study

    real = run_module.run_case
    calls = []

    def interrupt_second(case, sm, progress=None, controller=None):
        calls.append(case.name)
        if len(calls) == 2:
            raise KeyboardInterrupt
        return real(case, sm, progress=progress, controller=controller)

    monkeypatch.setattr(run_module, "run_case", interrupt_second)
    out = tmp_path / "out"
    with pytest.raises(KeyboardInterrupt):
        run_and_report(load_study(_study(tmp_path, SHORT.replace('duration =', 'claims = "paper"\nduration =', 1))),
                       out, quiet=True)
    provenance = json.loads((out / "study.json").read_text())
    assert provenance["interrupted"] is True
    assert provenance["cases_finished"] == ["reference"]
    assert provenance["cases_planned"] == ["reference", "eq13"]
    assert "interrupted" in (out / "claims.md").read_text().split("\n\n")[1]


@pytest.mark.slow
def test_exit_code_3_when_a_case_fails_and_0_when_it_may(tmp_path):
    wild = SHORT.replace("gp_times_fd = 100.0", "gp_times_fd = 5000.0").replace(
        "duration = 0.05", "duration = 0.3")
    proc = run("simulate", _study(tmp_path, wild), "--out", tmp_path / "o1", "--quiet", cwd=tmp_path)
    assert proc.returncode == 3, proc.stderr
    assert "eq13" in proc.stderr.splitlines()[-1] and "Traceback" not in proc.stderr
    assert (tmp_path / "o1" / "metrics.csv").is_file()  # the outputs are written all the same
    allowed = wild.replace('name = "eq13"\nlaw = "eq13"', 'name = "eq13"\nmay_fail = true\nlaw = "eq13"')
    proc = run("simulate", _study(tmp_path, allowed, "allowed.toml"), "--out", tmp_path / "o2",
               "--quiet", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert os.path.isfile(tmp_path / "o2" / "metrics.csv")


@pytest.mark.slow
def test_the_result_outputs_written_first_are_those_of_the_whole_report(tmp_path, sm):
    """The command line writes timeseries.csv and the figures while the reruns run
    (``write_result_outputs``), then the rest (``results_written=True``): the same files,
    byte for byte, as the report of the same run written in one call."""
    from stewart_pin.outputs.report import write_result_outputs, write_study_report
    from stewart_pin.studies.reader import load_study
    from stewart_pin.studies.run import run_study

    run = run_study(load_study(_study(tmp_path)), sm)
    whole, parts = tmp_path / "whole", tmp_path / "parts"
    summary = write_study_report(run, whole)
    write_result_outputs(run, parts)
    assert write_study_report(run, parts, results_written=True) == summary
    names = sorted(p.name for p in whole.iterdir())
    assert names == sorted(p.name for p in parts.iterdir()) and "fig6_stiffness.png" in names
    for name in names:
        assert (whole / name).read_bytes() == (parts / name).read_bytes(), name


@pytest.mark.parametrize("formatter", ["compiled", "python"])
def test_write_csv_writes_the_bytes_of_pandas_to_csv(tmp_path, monkeypatch, formatter):
    """A table of floats and strings is formatted in C++ or by ``plain_csv`` (rows a chunk at
    a time); either way the file holds exactly what ``to_csv(index=False)`` writes (floats as
    their shortest repr, missing values empty); a table it does not take (a quoted field,
    another dtype, one column) is pandas' own."""
    import numpy as np
    import pandas as pd

    from stewart_pin.outputs import export
    from stewart_pin.outputs.export import CSV_ROWS, plain_table, write_csv

    if formatter == "python":
        monkeypatch.setattr(export, "_compiled", lambda: None)
    else:
        assert export._compiled() is not None

    rng = np.random.default_rng(0)
    odd = [np.nan, -0.0, 0.0, np.inf, -np.inf, 1e16, 9999999999999998.0, 1e-4, 1e-5, 5e-324,
           1.7976931348623157e308, 0.1 + 0.2, 0.5630000000000001]
    x = np.concatenate([odd, rng.standard_normal(2 * CSV_ROWS + 7) * 10.0 ** rng.integers(-30, 30, 2 * CSV_ROWS + 7)])
    names = np.array(["a", None, "b c", ""], dtype=object)[np.arange(len(x)) % 4]
    table = pd.DataFrame({"case": pd.array(names, dtype="str"), "x": x, "y": x[::-1].copy()})
    others = [table.assign(case=["a,b"] + ["a"] * (len(x) - 1)), table.rename(columns={"x": 'x"'}),
              table.assign(n=1), table[["x"]]]
    for i, t in enumerate([table, table.iloc[:0], table.iloc[:5], *others]):
        write_csv(tmp_path / f"{i}.csv", t)
        t.to_csv(tmp_path / f"{i}.pandas.csv", index=False)
        assert (tmp_path / f"{i}.csv").read_bytes() == (tmp_path / f"{i}.pandas.csv").read_bytes(), i
    assert plain_table(table) and not any(plain_table(t) for t in others)


def test_the_compiled_csv_writer_fails_as_an_oserror_naming_the_file(tmp_path):
    """A full device (``/dev/full``) or a folder that does not exist: an ``OSError`` with the
    path and the system's reason, which the command line prints as one line."""
    import numpy as np
    import pandas as pd

    from stewart_pin.model.compiled import extension
    from stewart_pin.outputs.export import compiled_csv

    table = pd.DataFrame({"a": np.arange(50_000.0), "b": np.ones(50_000)})
    with pytest.raises(OSError, match="/dev/full: No space left on device"):
        compiled_csv(extension(), "/dev/full", table)
    missing = tmp_path / "no" / "t.csv"
    with pytest.raises(OSError, match=f"{missing}: No such file or directory"):
        compiled_csv(extension(), missing, table)


def test_the_compiled_float_text_is_pythons_repr():
    """``_kernel.float_repr`` (the C++ CSV's floats) against Python's ``repr`` on a million
    random bit patterns (every exponent) and on decimal numbers of up to 12 digits."""
    import numpy as np

    from stewart_pin.model.compiled import extension

    ext = extension()
    rng = np.random.default_rng(7)
    bits = rng.integers(0, 2**64 - 1, 1_000_000, dtype=np.uint64, endpoint=True)
    x = bits.view(np.float64)
    decimal = [round(v, int(d)) for v, d in zip((rng.standard_normal(200_000) * 10.0 ** rng.integers(
        -20, 20, 200_000)).tolist(), rng.integers(0, 12, 200_000).tolist())]
    for v in [*x[np.isfinite(x)].tolist(), *decimal, 0.0, -0.0, np.inf, -np.inf, 1e16, 1e15, 1e-4, 1e-5]:
        assert ext.float_repr(v) == repr(v), repr(v)
    assert ext.float_repr(np.nan) == ""


def test_save_figure_draws_the_figure_once(tmp_path, monkeypatch):
    """``save_figure`` lays the figure out and saves it with one draw (no dry-run draw
    before it), the figure's other drawings unchanged."""
    from matplotlib.figure import Figure

    from stewart_pin.outputs.plots import save_figure

    fig = Figure()
    fig.subplots().plot([0.0, 1.0], [1.0, 0.0], label="a line")
    fig.axes[0].legend(loc="best")
    draws = []
    draw = Figure.draw
    monkeypatch.setattr(Figure, "draw", lambda self, renderer: draws.append(1) or draw(self, renderer))
    save_figure(fig, tmp_path / "f.png")
    assert len(draws) == 1 and (tmp_path / "f.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
