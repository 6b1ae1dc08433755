"""Parameter set: Table 1 of the paper, loader validation and error messages."""

from __future__ import annotations

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import drillstring as ds
from drillstring.physics.parameters import TABLE1, load_parameters, round_like, table1


def test_table1_reproduced_to_printed_digits() -> None:
    rows = table1(load_parameters())
    assert len(rows) == len(TABLE1) == 15
    mismatched = [(r["symbol"], r["rounded"], r["printed"]) for r in rows if not r["match"]]
    assert mismatched == []


@pytest.mark.parametrize(
    "value, printed, expected",
    [
        (7.12932e-4, "7.13e-4", "7.13e-04"),
        (0.449963, "0.45", "0.45"),
        (50.641, "50.64", "50.64"),
        (7.397e-6, "7.39e-6", "7.40e-06"),
    ],
)
def test_round_like_uses_printed_significant_digits(
    value: float, printed: str, expected: str
) -> None:
    assert round_like(value, printed) == expected


def test_dimensional_values_match_spec_section5() -> None:
    p = load_parameters()
    assert p.M_a == pytest.approx(66_838, rel=1e-4)
    assert p.I_a == pytest.approx(145.4, rel=1e-3)
    assert p.alpha == pytest.approx(0.06447, rel=1e-4)  # r_spline tan 45 deg
    assert p.mu_w * p.normal_force(90.0) == pytest.approx(49.1e3, rel=2e-3)
    assert p.wearflat_arm * p.W_f == pytest.approx(10.93e3, rel=1e-3)
    assert p.normal_force(0.0) == 0.0


def test_user_file_overrides_a_subset(tmp_path) -> None:
    path = tmp_path / "rig.toml"
    path.write_text('[parameters.K_b]\nvalue = 2.0e6\nunit = "N/m"\n\n[parameters]\nn = 4\n')
    p = load_parameters(path)
    assert p.K_b == 2.0e6 and p.n == 4
    assert p.C_p == load_parameters().C_p
    assert "rig.toml" in p.name


@pytest.mark.parametrize(
    "text, message",
    [
        ("[parameters.K_bb]\nvalue = 1.0\n", "unknown parameter 'K_bb' (did you mean 'K_b'?)"),
        (
            "[parameters.K_b]\nvalue = 'stiff'\n",
            "parameter 'K_b' must be a number in N/m, got 'stiff'",
        ),
        (
            '[parameters.K_b]\nvalue = 1.0\nunit = "kN/m"\n',
            "must be given in 'N/m', got unit 'kN/m'",
        ),
        ("[parameters.n]\nvalue = 4.5\n", "parameter 'n' must be an integer"),
        ("[parameters.K_b]\nvalu = 1.0\n", "unknown field 'valu' (did you mean 'value'?)"),
        ("[parametrs.K_b]\nvalue = 1.0\n", "unknown top-level table 'parametrs' (did you mean"),
        ("[parameters.K_b]\nvalue = = 1\n", "at line 2"),
        (
            "[parameters.C_p]\nvalue = -5.0\n",
            "C_p = -5.0 N m/rad is invalid: must be a finite number > 0",
        ),
        (
            "[parameters.mass_ratio]\nvalue = 1.5\n",
            "mass_ratio = 1.5 is invalid: must lie strictly between 0 and 1",
        ),
        (
            "[parameters.n]\nvalue = 0\n",
            "n = 0 is invalid: the blade count must be an integer from 1 to 32",
        ),
        ("[parameters]\nK_b = true\n", "parameter 'K_b' must be a number in N/m, got True"),
        ("[parameters]\nC_p = [1.0]\n", "parameter 'C_p' must be a number in N m/rad, got [1.0]"),
        ('[parameters]\nn = "4"\n', "parameter 'n' must be an integer"),
        ("[parameters.D]\nvalue = 1979-05-27\n", "parameter 'D' must be a number"),
        ("[parameters.D]\nvalue = 1.0\nunit = 5\n", "parameter 'D' must be given in 'N s/m'"),
        ("parameters = 5\n", "'parameters' must be a table"),
    ],
)
def test_bad_parameter_files_get_clear_errors(tmp_path, text: str, message: str) -> None:
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(ds.InputError) as error:
        load_parameters(path)
    assert message in str(error.value) and str(path) in str(error.value)


def test_missing_file_names_the_path(tmp_path) -> None:
    with pytest.raises(ds.InputError, match=r"not found: tried '.*nothere\.toml'"):
        load_parameters(tmp_path / "nothere.toml")


def test_overrides_are_validated() -> None:
    with pytest.raises(ds.InputError, match=r"lead_angle = 90\.0 deg is invalid"):
        load_parameters().with_values(lead_angle=90.0)
    with pytest.raises(ds.InputError, match="did you mean 'K_b'"):
        load_parameters().with_values(Kb=1.0)
    assert math.isclose(
        load_parameters().with_values(lead_angle=30.0).alpha,
        0.06447 * math.tan(math.radians(30.0)),
        rel_tol=1e-4,
    )


@pytest.mark.parametrize(
    "data, message",
    [
        (
            bytes(range(256)),
            "is invalid: byte 0x80 at line 2 is not UTF-8 text: expected a TOML file",
        ),
        (b"[parameters]\nK_b = 1.0\n# caf\xe9\n", "byte 0xe9 at line 3 is not UTF-8 text"),
        (b"\x00\x01\x02binary", "is invalid: malformed TOML"),
        (b"[parameters]\nK_b = 1.0\n[parameters]\n", "at line 3"),
    ],
)
def test_files_that_are_not_toml_name_the_path(tmp_path, data: bytes, message: str) -> None:
    path = tmp_path / "rig.toml"
    path.write_bytes(data)
    with pytest.raises(ds.InputError) as error:
        load_parameters(path)
    assert str(path) in str(error.value) and message in str(error.value)


def test_a_directory_is_not_a_parameter_file(tmp_path) -> None:
    with pytest.raises(ds.InputError, match="is not a regular file: expected a TOML file"):
        load_parameters(tmp_path)


@settings(max_examples=150, deadline=None)
@given(
    data=st.one_of(
        st.binary(max_size=200),
        st.text(max_size=80).map(lambda t: ("[parameters]\n" + t).encode("utf-8", "surrogatepass")),
    )
)
def test_any_bytes_give_parameters_or_an_input_error_naming_the_file(
    tmp_path_factory, data: bytes
) -> None:
    path = tmp_path_factory.mktemp("bytes") / "p.toml"
    path.write_bytes(data)
    try:
        params = load_parameters(path)
    except ds.InputError as error:
        assert str(path) in str(error)
    else:
        assert isinstance(params, ds.Parameters)


READ_ONCE = """
import drillstring.tomlfile as tomlfile
parse = tomlfile.parse_toml
calls = []
def counted(data):
    calls.append(len(data))
    return parse(data)
tomlfile.parse_toml = counted
import drillstring as ds
from drillstring.physics.parameters import load_parameters
load_parameters(); load_parameters(); load_parameters(K_b=5e5)
ds.simulate("benchmark", duration=0.05)
ds.simulate("ast", duration=0.05, lead_angle=30.0, K_b=1e5)
ds.Problem("ast", ds.Scenario(lead_angle=20.0)).build()
print(len(calls))
"""


def test_the_builtin_parameter_file_is_parsed_once_per_process() -> None:
    """A fresh process that imports the package, loads the built-in set with and without
    overrides and builds and runs both models (with design inputs) parses the built-in
    parameter file exactly once (counted by wrapping the TOML reader before the import)."""
    import os
    import subprocess
    import sys
    from pathlib import Path

    src = str(Path(ds.__file__).resolve().parents[1])
    env = {**os.environ, "PYTHONPATH": src + os.pathsep + os.environ.get("PYTHONPATH", "")}
    out = subprocess.run(
        [sys.executable, "-c", READ_ONCE], capture_output=True, text=True, env=env, check=True
    )
    assert out.stdout.split()[-1] == "1"
