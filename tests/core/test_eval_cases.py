"""Case sets and the cases CSV: the named sets, a lossless round trip, one-line errors for bad input."""
import pytest

from tti_core.evaluation import cases as c
from tti_core.evaluation.cli import main

HEADER = "case,range_m,velocity_mps,intensity_mw_sr,atmosphere,azimuth_deg,elevation_deg,reps,seed\n"
GOOD = "a,2000,500,50,5,0,0,10,1\n"


def test_thesis_set_is_the_design_8_grid():
    cases = c.thesis_set()
    assert len(cases) == 24_300
    assert len({x.case for x in cases}) == len({x.seed for x in cases}) == 24_300
    assert {x.range_m for x in cases} == set(float(r) for r in range(100, 4501, 100))
    assert {x.velocity_mps for x in cases} == {250.0, 500.0, 750.0, 1000.0}
    assert {x.intensity_mw_sr for x in cases} == {5.0, 15.0, 50.0, 150.0, 500.0}
    assert {x.atmosphere for x in cases} == set(range(1, 28))
    assert {(x.reps_rings, x.reps_window) for x in cases} == {(50, 100)}
    assert {(x.azimuth_deg, x.elevation_deg, x.altitude_m) for x in cases} == {(0.0, 0.0, 1500.0)}


@pytest.mark.parametrize("name, size", [("thesis-small", 324), ("thesis-cells", 216)])
def test_cuts_of_the_thesis_set_keep_its_seeds(name, size):
    full = set(c.thesis_set())
    cut = c.named_set(name)
    assert len(cut) == size and set(cut) <= full


def test_offgrid_set_is_off_the_canonical_grid():
    cases = c.offgrid_set()
    assert len(cases) == 315
    assert all(x.range_m % 25 and x.velocity_mps % 25 for x in cases)
    assert any(x.arena == "urban" for x in cases) and any(x.azimuth_deg for x in cases)
    assert any(x.atmosphere == 0 and x.ozone_ppb not in (10.0, 40.0, 100.0) for x in cases)


@pytest.mark.parametrize("name", ["thesis-small", "offgrid"])
def test_write_then_read_gives_the_same_cases(tmp_path, name):
    cases = c.named_set(name)
    assert c.read_cases(c.write_cases(cases, tmp_path / "cases.csv")) == cases


def test_explicit_atmosphere_and_optional_columns():
    text = ("case,range_m,velocity_mps,intensity_mw_sr,ozone_ppb,visibility_km,arena,altitude_m,azimuth_deg,"
            "elevation_deg,reps,reps_window,seed\n# a comment line\nx,1000,400,20,33.5,17,desert,900,10,-5,7,30,3\n")
    (case,) = c.parse_cases(text)
    assert (case.atmosphere, case.ozone_ppb, case.visibility_km, case.arena, case.altitude_m) == (0, 33.5, 17.0,
                                                                                                 "desert", 900.0)
    assert (case.reps_rings, case.reps_window, case.tti_s) == (7, 30, 2.5)


def test_select_keeps_matching_cases_and_refuses_unknown_columns():
    cases = c.thesis_small_set()
    kept = c.select(cases, ["velocity_mps=500,250", "atmosphere=5"])
    assert kept and {x.velocity_mps for x in kept} == {250.0, 500.0} and {x.atmosphere for x in kept} == {5}
    with pytest.raises(c.CaseError, match="--where 'speed=5'"):
        c.select(cases, ["speed=5"])


BAD = [
    ("", "cases: empty file"),
    (HEADER, "cases: no cases"),
    (HEADER.replace("range_m", "rnage_m"), "cases header, column rnage_m: unknown column"),
    (HEADER.replace(",seed", ""), "cases header, column seed: missing column"),
    (HEADER.replace("atmosphere,", ""), "cases header, column atmosphere: missing column"),
    (HEADER + GOOD.replace("2000", "-5"), "cases row 1 (line 2), column range_m: range_m = -5 is out of range"),
    (HEADER + GOOD + GOOD.replace("a,", "b,").replace(",500,", ",fast,"),
     "cases row 2 (line 3), column velocity_mps: velocity_mps = 'fast' is not a number"),
    (HEADER + GOOD.replace(",5,0,0", ",28,0,0"), "row 1 (line 2), column atmosphere: atmosphere = 28 is out of range: accepted 1 <= atmosphere <= 27"),
    (HEADER + GOOD.replace(",10,1", ",0,1"), "row 1 (line 2), column reps: reps = 0 is out of range"),
    (HEADER + GOOD.replace(",0,0,", ",0,95,"), "row 1 (line 2), column elevation_deg"),
    (HEADER + GOOD.replace(",1\n", ",1.5\n"), "row 1 (line 2), column seed: seed = 1.5 is not an integer"),
    (HEADER + GOOD.replace("2000,500", "9000,1000"), "row 1 (line 2), column range_m: range_m = 9000 with"),
    (HEADER + GOOD + GOOD, "row 2 (line 3), column case: label 'a' already used in row 1"),
    (HEADER.replace("atmosphere", "ozone_ppb,visibility_km,arena") + "a,4500,3000,50,40,2,rural,0,0,10,1\n",
     "row 1 (line 2), column range_m: range_m = 4500 with velocity_mps = 3000 puts the window's start at 10500 m: "
     "accepted up to 9500 m in this atmosphere"),  # V 2 km is V at the surface: at 1.5 km the table reaches 9.5 km
    (HEADER + GOOD.replace("\n", ",7\n"), "row 1 (line 2), column seed: the row has more fields"),
    (HEADER.replace("atmosphere", "ozone_ppb,visibility_km,arena") + "a,2000,500,50,40,23,jungle,0,0,10,1\n",
     "row 1 (line 2), column arena: arena = 'jungle' is not accepted"),
    (HEADER.replace("atmosphere", "ozone_ppb,visibility_km,arena") + "a,2000,500,50,40,,rural,0,0,10,1\n",
     "row 1 (line 2), column visibility_km: visibility_km is empty"),
    (HEADER.replace("atmosphere", "atmosphere,ozone_ppb") + "a,2000,500,50,5,40,0,0,10,1\n",
     "row 1 (line 2), column ozone_ppb: give atmosphere (a preset) or"),
]


@pytest.mark.parametrize("text, message", BAD)
def test_bad_input_is_one_line_naming_row_and_column(text, message):
    with pytest.raises(c.CaseError) as err:
        c.parse_cases(text)
    assert message in str(err.value) and "\n" not in str(err.value)


def test_cli_exits_2_with_one_line_on_bad_input(tmp_path, capsys):
    path = tmp_path / "cases.csv"
    path.write_text(HEADER + GOOD.replace("2000", "-5"))
    assert main(["run", "--cases", str(path), "--no-progress", "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "row 1 (line 2), column range_m" in err
    assert main(["cases", "--set", "offgrid", "--reps", "0", "--out", str(tmp_path / "x.csv")]) == 2
    assert main(["run", "--set", "thesis-small", "--estimators", "pm-thesis,nope", "--no-progress"]) == 2
    assert "unknown key 'nope'" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()
