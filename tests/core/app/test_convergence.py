"""A convergence study runs one configuration at several spacings and reports its error
against the case's reference as the paper's Tables 3-4 and Figure 7."""

import json
import re
from pathlib import Path

import pytest

from sphfv.core.app.cli import main
from sphfv.core.app.convergence import run_study
from sphfv.core.errors import ConfigError
from sphfv.plugins.cases.shock_tubes import Sod

SOD = {"case": {"name": "sod"}, "integrator": {"t_end": 0.05}}
DXS = [1 / 100, 1 / 200, 1 / 400]
HEADER = "| dx | L1 | L2 | Linf | O(L1) | O(L2) | O(Linf) |"
# Coarse enough that a study takes milliseconds once the kernels are compiled.
TINY = [0.1, 0.05]


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    return run_study(SOD, DXS, output_directory=tmp_path_factory.mktemp("sod"))


def _table_rows(markdown: str, field: str) -> list[list[str]]:
    lines = markdown.split(f"### {field}\n", 1)[1].split("\n\n", 1)[0].strip().splitlines()
    assert lines[0] == HEADER
    return [[cell.strip() for cell in line.strip("|").split("|")] for line in lines[2:]]


def test_sod_errors_decrease_as_the_spacing_is_refined(study):
    for norm in ("L1", "L2", "Linf"):
        rho = study.errors("rho", norm)
        assert rho[0] > rho[1] > rho[2] > 0
    for norm in ("L1", "L2"):
        vx = study.errors("vx", norm)
        assert vx[0] > vx[1] > vx[2] > 0


def test_sod_density_converges_at_below_first_order_in_l1_as_at_a_shock(study):
    # Measured (first-order Vila scheme, Rusanov, t = 0.05): L1(rho) = 1.48E-02, 1.12E-02,
    # 7.78E-03, orders 0.40 and 0.53; L2 orders 0.28, 0.40. A discontinuity caps the
    # L1 order of a first-order scheme at 1, smeared over a few particles even less.
    orders = study.orders("rho", "L1")
    assert orders[0] is None
    assert all(0.3 < order < 1.2 for order in orders[1:]), orders


def test_each_spacing_is_its_own_run_with_its_own_snapshot_directory(study):
    assert study.dxs == DXS
    assert [r.particles for r in study.resolutions] == [100, 200, 400]
    assert all(r.time == pytest.approx(0.05) and r.steps > 0 and r.wall_time > 0
               for r in study.resolutions)
    for run in study.resolutions:
        assert run.directory.endswith(f"dx_{run.dx}")
        snapshots = sorted(path.name for path in Path(run.directory).glob("*.h5"))
        assert snapshots == ["snapshot_0000.h5", "snapshot_0001.h5"]


def test_markdown_has_the_paper_header_and_one_row_per_spacing_per_field(study):
    markdown = study.markdown()
    assert markdown.count(HEADER) == 2
    for field in ("rho", "vx"):
        rows = _table_rows(markdown, field)
        assert len(rows) == 3
        assert [row[0] for row in rows] == ["1.00E-02", "5.00E-03", "2.50E-03"]
        assert rows[0][4:] == ["-", "-", "-"]
        assert all(re.fullmatch(r"\d\.\d\dE[+-]\d\d", cell) for row in rows for cell in row[:4])
        assert all(re.fullmatch(r"-?\d+\.\d\d", cell) for row in rows[1:] for cell in row[4:])
        assert rows[1][1] == f"{study.errors(field, 'L1')[1]:.2E}"
        assert rows[2][4] == f"{study.orders(field, 'L1')[2]:.2f}"


def test_plot_writes_a_png(study, tmp_path):
    path = study.plot(tmp_path / "errors.png")
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_snapshots_go_under_the_configs_output_directory_by_default(tmp_path):
    result = run_study(SOD, TINY, fields=("p",),
                       overrides=[f"output.directory={json.dumps(str(tmp_path / 'runs'))}"])
    assert result.directory == str(tmp_path / "runs")
    assert all((tmp_path / "runs" / f"dx_{dx}" / "snapshot_0001.h5").is_file() for dx in TINY)


@pytest.mark.parametrize("dxs,fields,message", [
    ([0.1], ("rho",), "at least 2 spacings"),
    ([0.1, 0.0], ("rho",), "must be positive"),
    ([0.1, 0.05, 0.1], ("rho",), "must be distinct"),
    (TINY, ("vy",), "field 'vy': not a primitive variable of euler; valid: rho, vx, p")])
def test_bad_spacings_and_unknown_fields_are_refused_before_anything_runs(tmp_path, dxs,
                                                                          fields, message):
    with pytest.raises(ConfigError, match=re.escape(message)):
        run_study(SOD, dxs, fields, output_directory=tmp_path)
    assert not any(tmp_path.iterdir())


@pytest.mark.parametrize("reference,message", [
    (lambda self, equation, time, positions: None, "field 'rho': case 'sod' has no reference"),
    (lambda self, equation, time, positions: {"rho": positions[:, 0]},
     "field 'vx': not in the reference of case 'sod'; it has rho")])
def test_a_missing_reference_or_reference_field_is_an_error_naming_the_field(
        tmp_path, monkeypatch, reference, message):
    monkeypatch.setattr(Sod, "reference", reference)
    with pytest.raises(ConfigError, match=re.escape(message)):
        run_study(SOD, TINY, output_directory=tmp_path)


def test_cli_prints_the_tables_and_writes_convergence_md_and_png(tmp_path, capsys):
    config = tmp_path / "sod.json"
    config.write_text(json.dumps(SOD))
    out = tmp_path / "study"
    assert main(["convergence", str(config), "--dx", "0.02", "0.01", "--field", "rho",
                 "--set", "integrator.cfl=0.3", "-o", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "### rho" in printed and "### vx" not in printed and HEADER in printed
    assert "integrator.cfl" not in printed
    markdown, png = out / "convergence.md", out / "convergence.png"
    assert printed.rstrip().splitlines()[-2:] == [str(markdown), str(png)]
    assert len(_table_rows(markdown.read_text(), "rho")) == 2
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize("arguments,message", [
    (["--dx", "0.1"], "at least 2 spacings dx, got 1"),
    (["--dx", "0.1", "-0.05"], "spacings dx must be positive"),
    (["--dx", "0.1", "abc"], "--dx 0.1 abc: expected numbers"),
    (["--dx", "0.1", "0.05", "--field", "rhoo"], "field 'rhoo': not a primitive variable"),
    (["--dx", "0.1", "0.05", "--set", "integrator.cfl=-1"], "[integrator] cfl")])
def test_cli_bad_input_exits_with_status_2_and_one_line(tmp_path, capsys, arguments, message):
    config = tmp_path / "sod.json"
    config.write_text(json.dumps(SOD))
    assert main(["convergence", str(config), *arguments, "-o", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err and err.count("\n") == 1


def test_a_3d_study_measures_the_planar_tube_against_the_1d_solution(tmp_path):
    # sod-3d at dx = 0.04 and 0.02 (900 and 7,200 particles), first order, t = 0.05:
    # the reference is the 1D exact solution at every particle's x, and the errors fall
    # as in 1D (measured L1(rho) 2.64e-2, 1.95e-2: order 0.44; in 1D above 0.40, 0.53).
    study = run_study({"case": {"name": "sod-3d"}, "integrator": {"t_end": 0.05}},
                      [0.04, 0.02], output_directory=tmp_path)
    assert [r.particles for r in study.resolutions] == [900, 7200]
    rho = study.errors("rho", "L1")
    assert rho[0] > rho[1] > 0
    assert 0.3 < study.orders("rho", "L1")[1] < 1.2
