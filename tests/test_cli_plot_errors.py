"""``uvpilot plot`` and ``--plot`` refuse what they cannot draw, with the file named, before any run."""

from __future__ import annotations

import pytest

from uvpilot.cli import main

from conftest import ROOT


@pytest.mark.parametrize("content, what", [
    (b"", "the file is empty; expected a GNC CSV log"),
    (b"\x89PNG\r\n\x1a\n\x00\x00binary", "the file is not UTF-8 text"),
    (b"a,b,c\n1,2,3\n", ":1: not a uvpilot GNC CSV log: no t_s, north_m, east_m column"),
    (b"t_s,north_m,east_m\n0,0,0\n0.02,abc,0\n", ":3: expected numbers, got 'abc'"),
    (b"t_s,north_m,east_m\n", "the log has a header but no rows"),
])
def test_plot_of_a_file_it_cannot_draw_is_a_clear_error(tmp_path, capsys, content: bytes, what: str) -> None:  # noqa: ANN001
    src = tmp_path / "log.csv"
    src.write_bytes(content)
    out = tmp_path / "out.png"
    assert main(["plot", str(src), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert f"uvpilot: {src}" in err and what in err, err
    assert not out.exists()


def test_a_plot_file_of_an_unknown_format_is_refused_before_the_run(tmp_path, capsys) -> None:  # noqa: ANN001
    with pytest.raises(SystemExit) as ei:
        main(["sim", str(ROOT / "missions" / "lake-survey.yaml"), "--plot", str(tmp_path / "x.txt")])
    assert ei.value.code == 2
    assert "expected a file ending in .png, .pdf, .svg, got" in capsys.readouterr().err


def test_a_real_log_still_plots(tmp_path) -> None:  # noqa: ANN001
    log = tmp_path / "log.csv"
    log.write_text("t_s,north_m,east_m,psi_rad\n0,0,0,0\n0.02,0.03,0,0\n0.04,0.06,0.001,0.01\n")
    out = tmp_path / "out.svg"
    assert main(["plot", str(log), "--out", str(out)]) == 0
    assert out.stat().st_size > 1000
