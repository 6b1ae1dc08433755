"""The command-line interface: output, exit statuses and messages."""

from __future__ import annotations

import json

import pytest

from drillstring.cli.main import main


def run(capsys, *args: str) -> tuple[int, str, str]:
    code = main(list(args))
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def test_simulate_json_has_the_documented_keys(capsys) -> None:
    code, out, err = run(capsys, "simulate", "--json")
    assert code == 0, err
    objects = [json.loads(line) for line in out.splitlines()]
    assert [o["model"] for o in objects] == ["benchmark", "ast"]
    for o in objects:
        for key in ("rop_m_per_s", "efficiency", "efficiency_paper", "stick_fraction", "status",
                    "nominal_rop_m_per_s", "cycles", "dt_s"):
            assert key in o
        assert o["status"] == "ok" and o["cycles"] >= 5
    assert objects[0]["rop_m_per_s"] == pytest.approx(3.94e-3, rel=0.05)
    assert objects[1]["rop_m_per_s"] == pytest.approx(6.08e-3, rel=0.05)


def test_simulate_table_shows_paper_values_and_writes_plot(capsys, tmp_path) -> None:
    png = tmp_path / "fig.png"
    code, out, _ = run(capsys, "simulate", "--model", "benchmark", "--plot", str(png))
    assert code == 0
    assert "ROP [m/s]" in out and "3.940e-03" in out and "status" in out
    assert png.stat().st_size > 10_000 and png.read_bytes()[:4] == b"\x89PNG"


@pytest.mark.parametrize("args, message", [
    (["simulate", "--rpm", "-3"], "rpm = -3.0 RPM is invalid"),
    (["simulate", "--wob", "150"], "W0 = 150 kN is at or below the full wearflat force"),
    (["simulate", "--inclination", "95"], "inclination = 95.0 deg is invalid: must lie in [0, 90]"),
    (["simulate", "--delta", "1.5"], "Delta = 1.5 is invalid"),
    (["simulate", "--lead-angle", "0"], "lead_angle = 0.0 deg is invalid"),
    (["simulate", "--model", "rigid"], "Invalid value for '--model'"),
    (["simulate", "--bogus"], "No such option: --bogus"),
    (["simulate", "--dt", "0.5"], "dt = 0.5 s is invalid: must be below the explicit stability"),
    (["simulate", "--params", "/nonexistent/rig.toml"], "not found: tried '/nonexistent/rig.toml'"),
])
def test_bad_input_exits_2_with_one_line(capsys, args, message) -> None:
    code, out, err = run(capsys, *args)
    assert code == 2
    assert message in err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err


def test_debug_flag_shows_the_traceback(capsys) -> None:
    code, _, err = run(capsys, "--debug", "simulate", "--rpm", "-3")
    assert code == 2 and "Traceback" in err


def test_failed_simulation_exits_1_and_says_why(capsys) -> None:
    code, out, err = run(capsys, "simulate", "--model", "benchmark", "--duration", "5", "--json")
    assert code == 1
    assert json.loads(out)["status"] == "unsettled"
    assert "status unsettled" in err


def test_params_prints_table1_next_to_printed_values(capsys) -> None:
    code, out, _ = run(capsys, "params")
    assert code == 0
    assert "50.64" in out and "16.15" in out and "NO" not in out
