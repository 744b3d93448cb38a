"""Evaluation cases: one engagement geometry per case, read from CSV or built as a named set.

A case is the engagement at the END of its data windows (thesis 3.6.1): the range there, a
constant closing velocity, a source intensity, an atmosphere (a thesis table 3.1 preset or
explicit continuous values), a fixed angle of arrival, how many Monte Carlo repetitions each
kind of estimator gets, and the seed of its draws. The CSV format is in docs/evaluation.md.

Bad input never gets past `read_cases`: a CaseError (a ValueError) whose one line names the
file, the row and the column, e.g. ``cases.csv row 3 (line 4), column range_m: range_m = -5 is
out of range: accepted 50 <= range_m <= 10000 m``.
"""
from __future__ import annotations

import csv
import io
import itertools
from dataclasses import asdict, dataclass, fields, replace
from pathlib import Path

import numpy as np

from tti_core.physics.atmosphere import ARENAS, N_PRESETS, Atmosphere, preset, preset_levels
from tti_core.validation import check_choice, check_int, check_range

#: Window length both streams of a case cover: 20 bins of 10 frames = 200 frames of 10 ms.
WINDOW_S = 2.0
#: Ranges the physics tables cover (scattering_tables TABLE_RANGE_MIN_M, _MAX_M, with a margin):
#: the whole window must lie inside, and inside its atmosphere's table (window_reach_m).
RANGE_LIMITS_M = (50.0, 9500.0)
REACH_MARGIN = 1e-3
VELOCITY_LIMITS_MPS = (10.0, 3000.0)
INTENSITY_LIMITS_MW_SR = (1e-3, 1e5)
MAX_REPS = 100_000

REQUIRED = ("case", "range_m", "velocity_mps", "intensity_mw_sr", "azimuth_deg", "elevation_deg", "seed")
PRESET_COLUMN = "atmosphere"
EXPLICIT_COLUMNS = ("ozone_ppb", "visibility_km", "arena")
OPTIONAL = ("altitude_m", "reps", "reps_rings", "reps_window")
COLUMNS = REQUIRED + (PRESET_COLUMN,) + EXPLICIT_COLUMNS + OPTIONAL


class CaseError(ValueError):
    """Bad cases input; the message is the one line a user sees."""


@dataclass(frozen=True)
class Case:
    """One evaluation case. atmosphere is the preset number (1..27) or 0 for explicit values;
    ozone_ppb, visibility_km, arena and altitude_m are always filled in (the preset's for a preset)."""

    case: str
    range_m: float
    velocity_mps: float
    intensity_mw_sr: float
    atmosphere: int
    ozone_ppb: float
    visibility_km: float
    arena: str
    altitude_m: float
    azimuth_deg: float
    elevation_deg: float
    reps_rings: int
    reps_window: int
    seed: int

    @property
    def tti_s(self) -> float:
        """True time to intercept from the end of the window."""
        return self.range_m / self.velocity_mps

    def make_atmosphere(self) -> Atmosphere:
        return Atmosphere(self.ozone_ppb, self.visibility_km, self.arena, self.altitude_m)

    @property
    def atmosphere_key(self) -> tuple:
        """What the signal model of a case depends on besides range, velocity and intensity."""
        return (self.ozone_ppb, self.visibility_km, self.arena, self.altitude_m, self.azimuth_deg,
                self.elevation_deg)

    def levels(self) -> tuple[str, str, str]:
        """(ozone, visibility, arena) levels of a preset as table 3.1 names them; '' for explicit."""
        return preset_levels(self.atmosphere) if self.atmosphere else ("", "", self.arena)


FIELDS = tuple(f.name for f in fields(Case))


def _number(column: str, text: str, low: float, high: float, unit: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise ValueError(f"{column} = {text!r} is not a number") from None
    return check_range(column, value, low, high, unit)


def _integer(column: str, text: str, low: int, high: int) -> int:
    try:
        value = float(text)
    except ValueError:
        raise ValueError(f"{column} = {text!r} is not an integer") from None
    return check_int(column, value, low, high)


def make_case(case: str, range_m: float, velocity_mps: float, intensity_mw_sr: float, *, atmosphere: int = 0,
              ozone_ppb: float | None = None, visibility_km: float | None = None, arena: str | None = None,
              altitude_m: float | None = None, azimuth_deg: float = 0.0, elevation_deg: float = 0.0,
              reps_rings: int = 50, reps_window: int = 100, seed: int = 1) -> Case:
    """A checked Case from a preset number (atmosphere > 0) or explicit atmosphere values."""
    row = {"case": case, "range_m": range_m, "velocity_mps": velocity_mps, "intensity_mw_sr": intensity_mw_sr,
           "azimuth_deg": azimuth_deg, "elevation_deg": elevation_deg, "seed": seed,
           "reps_rings": reps_rings, "reps_window": reps_window}
    if atmosphere:
        row["atmosphere"] = atmosphere
    else:
        row.update(ozone_ppb=ozone_ppb, visibility_km=visibility_km, arena=arena)
    if altitude_m is not None:
        row["altitude_m"] = altitude_m
    return case_from_row({k: "" if v is None else str(v) for k, v in row.items()}, f"case {case!r}")


def case_from_row(row: dict[str, str], where: str) -> Case:
    """A Case from one CSV row (strings; '' = not given); CaseError names where and the column."""
    column = "case"
    try:
        values = {}
        label = row.get("case", "").strip()
        if not label:
            raise ValueError("case is empty: give each case a label")
        values["case"] = label
        for column, low, high, unit in (("range_m", *RANGE_LIMITS_M, "m"),
                                        ("velocity_mps", *VELOCITY_LIMITS_MPS, "m/s"),
                                        ("intensity_mw_sr", *INTENSITY_LIMITS_MW_SR, "mW/sr"),
                                        ("azimuth_deg", -180.0, 180.0, "deg"),
                                        ("elevation_deg", -90.0, 90.0, "deg")):
            values[column] = _number(column, _given(row, column), low, high, unit)
        column = "seed"
        values["seed"] = _integer(column, _given(row, column), 0, 2**63 - 1)
        values.update(_atmosphere(row, where))
        for field in ("reps_rings", "reps_window"):
            column = field if row.get(field, "").strip() else "reps"  # reps: the default of both
            values[field] = _integer(column, _given(row, column), 1, MAX_REPS)
        column = "range_m"
        start_m = values["range_m"] + WINDOW_S * values["velocity_mps"]
        reach_m = window_reach_m(values)
        if start_m > reach_m:
            raise ValueError(f"range_m = {values['range_m']:g} with velocity_mps = {values['velocity_mps']:g} "
                             f"puts the window's start at {start_m:g} m: accepted up to {reach_m:g} m in this "
                             "atmosphere (its scattering table's reach)")
    except CaseError:
        raise
    except ValueError as err:
        raise CaseError(f"{where}, column {column}: {err}") from None
    return Case(**values)


def window_reach_m(values: dict) -> float:
    """The farthest range a window may start at: RANGE_LIMITS_M[1], or less where the atmosphere's
    scattering table stops sooner (low visibility), with a margin for the bound's finite differences."""
    from tti_core.physics.scattering_tables import table_for

    atmosphere = Atmosphere(values["ozone_ppb"], values["visibility_km"], values["arena"], values["altitude_m"])
    return min(RANGE_LIMITS_M[1], table_for(atmosphere).max_range_m / (1.0 + REACH_MARGIN))


def _given(row: dict[str, str], column: str) -> str:
    text = row.get(column, "").strip()
    if not text:
        raise ValueError(f"{column} is empty")
    return text


def _atmosphere(row: dict[str, str], where: str) -> dict:
    """The Case fields of the row's atmosphere: a preset, or explicit values, not both."""
    number = row.get(PRESET_COLUMN, "").strip()
    explicit = {c: row.get(c, "").strip() for c in EXPLICIT_COLUMNS}
    altitude_text = row.get("altitude_m", "").strip()
    if number and any(explicit.values()):
        given = next(c for c, v in explicit.items() if v)
        raise CaseError(f"{where}, column {given}: give atmosphere (a preset) or "
                        f"{' + '.join(EXPLICIT_COLUMNS)}, not both")
    if number:
        n = _column(where, PRESET_COLUMN, lambda: _integer(PRESET_COLUMN, number, 1, N_PRESETS))
        base = preset(n)
        fields_ = {"atmosphere": n, "ozone_ppb": base.ozone_ppb, "visibility_km": base.visibility_km,
                   "arena": base.arena, "altitude_m": base.altitude_m}
    else:
        missing = [c for c, v in explicit.items() if not v]
        if missing:
            raise CaseError(f"{where}, column {missing[0]}: {missing[0]} is empty: give atmosphere (a preset "
                            f"1..{N_PRESETS}) or all of {', '.join(EXPLICIT_COLUMNS)}")
        fields_ = {"atmosphere": 0,
                   "ozone_ppb": _column(where, "ozone_ppb", lambda: _number("ozone_ppb", explicit["ozone_ppb"],
                                                                            0.0, 300.0, "ppb")),
                   "visibility_km": _column(where, "visibility_km", lambda: _number(
                       "visibility_km", explicit["visibility_km"], 2.0, 300.0, "km")),
                   "arena": _column(where, "arena", lambda: check_choice("arena", explicit["arena"], ARENAS)),
                   "altitude_m": 1500.0}
    if altitude_text:
        fields_["altitude_m"] = _column(where, "altitude_m",
                                        lambda: _number("altitude_m", altitude_text, 0.0, 11000.0, "m"))
        if fields_["atmosphere"] and fields_["altitude_m"] != preset(fields_["atmosphere"]).altitude_m:
            fields_["atmosphere"] = 0  # the preset's ozone, visibility and arena at another altitude
    return fields_


def _column(where: str, column: str, parse):
    try:
        return parse()
    except ValueError as err:
        raise CaseError(f"{where}, column {column}: {err}") from None


def read_cases(path) -> list[Case]:
    """Cases of a CSV file (header line, one case a row); CaseError on any bad input."""
    path = Path(path)
    try:
        text = path.read_text()
    except (OSError, UnicodeDecodeError) as err:
        raise CaseError(f"{path}: cannot read it ({err})") from None
    return parse_cases(text, str(path))


def parse_cases(text: str, name: str = "cases") -> list[Case]:
    """Cases of CSV text; name is what messages call the file."""
    lines = [line for line in text.splitlines() if line.strip() and not line.lstrip().startswith("#")]
    if not lines:
        raise CaseError(f"{name}: empty file: expected a header line with the columns {', '.join(REQUIRED)}, "
                        f"and atmosphere or {', '.join(EXPLICIT_COLUMNS)}")
    reader = csv.DictReader(io.StringIO("\n".join(lines)))
    header = [h.strip() for h in reader.fieldnames or []]
    reader.fieldnames = header
    unknown = [h for h in header if h not in COLUMNS]
    if unknown:
        raise CaseError(f"{name} header, column {unknown[0]}: unknown column; accepted: {', '.join(COLUMNS)}")
    duplicated = [h for h in header if header.count(h) > 1]
    if duplicated:
        raise CaseError(f"{name} header, column {duplicated[0]}: given twice")
    missing = [c for c in REQUIRED if c not in header]
    if PRESET_COLUMN not in header and not all(c in header for c in EXPLICIT_COLUMNS):
        missing.append(next(c for c in (PRESET_COLUMN,) + EXPLICIT_COLUMNS if c not in header))
    if "reps" not in header and not {"reps_rings", "reps_window"} <= set(header):
        missing.append("reps")
    if missing:
        raise CaseError(f"{name} header, column {missing[0]}: missing column")
    cases, seen = [], {}
    for number, row in enumerate(reader, start=1):
        where = f"{name} row {number} (line {number + 1})"
        if None in row or any(v is None for v in row.values()):
            raise CaseError(f"{where}, column {header[-1]}: the row has {'more' if None in row else 'fewer'} "
                            f"fields than the header's {len(header)}")
        case = case_from_row(row, where)
        if case.case in seen:
            raise CaseError(f"{where}, column case: label {case.case!r} already used in row {seen[case.case]}")
        seen[case.case] = number
        cases.append(case)
    if not cases:
        raise CaseError(f"{name}: no cases: the file has a header but no rows")
    return cases


def write_cases(cases, path) -> Path:
    """Write cases as CSV that read_cases reads back to the same cases."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    columns = ("case", "range_m", "velocity_mps", "intensity_mw_sr", "atmosphere", "ozone_ppb", "visibility_km",
               "arena", "altitude_m", "azimuth_deg", "elevation_deg", "reps_rings", "reps_window", "seed")
    with path.open("w", newline="") as out:
        writer = csv.DictWriter(out, columns)
        writer.writeheader()
        for case in cases:
            row = {k: _text(v) for k, v in asdict(case).items()}
            if case.atmosphere:
                row.update(ozone_ppb="", visibility_km="", arena="", altitude_m="")
            else:
                row["atmosphere"] = ""
            writer.writerow(row)
    return path


def _text(value) -> str:
    return format(value, ".12g") if isinstance(value, float) else str(value)


# --- named sets ------------------------------------------------------------------------------------

THESIS_RANGES_M = tuple(float(r) for r in range(100, 4501, 100))
THESIS_VELOCITIES_MPS = (250.0, 500.0, 750.0, 1000.0)
THESIS_INTENSITIES_MW_SR = (5.0, 15.0, 50.0, 150.0, 500.0)
THESIS_REPS_RINGS, THESIS_REPS_WINDOW = 50, 100  # thesis 3.6.1 (PM) and 4.5 (CF)
#: The (velocity, range) cells at 50 mW/sr whose rms the thesis quotes (docs/design.md 8, thesis 5.2).
THESIS_CELLS = ((500.0, 2000.0), (500.0, 1000.0), (250.0, 2000.0), (250.0, 1000.0), (250.0, 3000.0),
                (250.0, 1500.0), (750.0, 3000.0), (750.0, 1500.0))


def thesis_set() -> list[Case]:
    """docs/design.md 8: 45 ranges x 4 velocities x 5 intensities x 27 atmospheres = 24,300 cases.

    The seed of a case is its position in this grid (+1), so a subset (thesis-small, --where)
    draws exactly what the full set draws for the same cases.
    """
    grid = itertools.product(range(1, N_PRESETS + 1), THESIS_VELOCITIES_MPS, THESIS_INTENSITIES_MW_SR,
                             THESIS_RANGES_M)
    cases = []
    for index, (atm, velocity, intensity, range_m) in enumerate(grid):
        base = preset(atm)
        cases.append(Case(f"A{atm:02d}-v{velocity:g}-J{intensity:g}-R{range_m:g}", range_m, velocity, intensity,
                          atm, base.ozone_ppb, base.visibility_km, base.arena, base.altitude_m, 0.0, 0.0,
                          THESIS_REPS_RINGS, THESIS_REPS_WINDOW, index + 1))
    return cases


def thesis_small_set() -> list[Case]:
    """A quick cut of the thesis set: every 5th range, 5 / 50 / 500 mW/sr, ATM 4, 5, 6 (rural,
    nominal visibility, low / nominal / high ozone): 324 cases, same seeds as in the full set."""
    return [c for c in thesis_set() if c.range_m % 500 == 0 and c.intensity_mw_sr in (5.0, 50.0, 500.0)
            and c.atmosphere in (4, 5, 6)]


def thesis_cells_set() -> list[Case]:
    """The thesis cells of docs/design.md 8 (50 mW/sr) in all 27 atmospheres: 216 cases, same seeds as the full set."""
    return [c for c in thesis_set() if c.intensity_mw_sr == 50.0 and (c.velocity_mps, c.range_m) in THESIS_CELLS]


#: Atmospheres and AOAs the canonical set never saw (thesis 3.6.1 and 5.2.3 regret not testing them):
#: (ozone ppb, visibility km, arena, azimuth deg, elevation deg), or a preset number with an AOA.
OFFGRID_ATMOSPHERES = (
    (20.0, 12.0, "rural", 0.0, 0.0),  # between the low and nominal ozone and visibility levels
    (65.0, 35.0, "desert", 30.0, -10.0),  # between nominal and high, off boresight
    (25.0, 8.0, "maritime", -60.0, 20.0),
    (140.0, 70.0, "rural", 120.0, 5.0),  # beyond the grid: more ozone, clearer air
    (40.0, 23.0, "urban", 45.0, 35.0),  # an arena outside the set, near a cube corner
    (5, 30.0, -10.0),  # ATM 5 itself, off boresight: the AOA effect alone
    (5, 0.0, 0.0),  # ATM 5 on boresight: off-grid range and velocity alone
)
OFFGRID_RANGES_M = (537.0, 1262.0, 2143.0, 3371.0, 4180.0)
OFFGRID_VELOCITIES_MPS = (330.0, 615.0, 910.0)
OFFGRID_INTENSITIES_MW_SR = (15.0, 50.0, 150.0)
OFFGRID_SEED_BASE = 10_000_000


def offgrid_set() -> list[Case]:
    """7 atmosphere/AOA settings x 5 ranges x 3 velocities x 3 intensities = 315 cases, off the
    canonical grid in range (25 m step) and velocity (25 m/s step)."""
    cases = []
    grid = itertools.product(enumerate(OFFGRID_ATMOSPHERES), OFFGRID_VELOCITIES_MPS, OFFGRID_INTENSITIES_MW_SR,
                             OFFGRID_RANGES_M)
    for index, ((k, spec), velocity, intensity, range_m) in enumerate(grid):
        if len(spec) == 3:
            atm = dict(atmosphere=int(spec[0]))
            az, el = spec[1:]
        else:
            atm = dict(ozone_ppb=spec[0], visibility_km=spec[1], arena=spec[2])
            az, el = spec[3:]
        cases.append(make_case(f"X{k + 1}-v{velocity:g}-J{intensity:g}-R{range_m:g}", range_m, velocity, intensity,
                               azimuth_deg=az, elevation_deg=el, reps_rings=THESIS_REPS_RINGS,
                               reps_window=THESIS_REPS_WINDOW, seed=OFFGRID_SEED_BASE + index, **atm))
    return cases


#: The world the nodes meet (docs/design.md 8; issue 18): every atmosphere, AOA and geometry drawn once,
#: with a fixed seed, from continuous distributions over the prior box. Nothing is tuned to it.
WORLD_CASES = 600
WORLD_SEED = 20_261_218
WORLD_OZONE_PPB = (0.0, 150.0)  # uniform
WORLD_VISIBILITY_KM = (3.0, 100.0)  # log-uniform
WORLD_RANGES_M = (300.0, 4500.0)  # uniform
WORLD_VELOCITIES_MPS = (200.0, 1100.0)  # uniform
WORLD_INTENSITIES_MW_SR = (5.0, 500.0)  # log-uniform
WORLD_SEED_BASE = 20_000_000


def world_set() -> list[Case]:
    """WORLD_CASES cases: ozone uniform 0-150 ppb, visibility log-uniform 3-100 km, the four arenas
    equally likely, the AOA uniform over the sphere, range uniform 300-4500 m, velocity uniform
    200-1100 m/s, intensity log-uniform 5-500 mW/sr, at the thesis's altitude and repetitions."""
    rng = np.random.default_rng(WORLD_SEED)
    n = WORLD_CASES
    ozone = rng.uniform(*WORLD_OZONE_PPB, n)
    visibility = np.exp(rng.uniform(*np.log(WORLD_VISIBILITY_KM), n))
    arena = rng.integers(len(ARENAS), size=n)
    azimuth = rng.uniform(-180.0, 180.0, n)
    elevation = np.degrees(np.arcsin(rng.uniform(-1.0, 1.0, n)))
    range_m = rng.uniform(*WORLD_RANGES_M, n)
    velocity = rng.uniform(*WORLD_VELOCITIES_MPS, n)
    intensity = np.exp(rng.uniform(*np.log(WORLD_INTENSITIES_MW_SR), n))
    return [make_case(f"W{k + 1:03d}", round(float(range_m[k]), 1), round(float(velocity[k]), 1),
                      round(float(intensity[k]), 3), ozone_ppb=round(float(ozone[k]), 2),
                      visibility_km=round(float(visibility[k]), 3), arena=ARENAS[int(arena[k])],
                      azimuth_deg=round(float(azimuth[k]), 2), elevation_deg=round(float(elevation[k]), 2),
                      reps_rings=THESIS_REPS_RINGS, reps_window=THESIS_REPS_WINDOW, seed=WORLD_SEED_BASE + k)
            for k in range(n)]


NAMED_SETS = {"world": world_set, "thesis": thesis_set, "thesis-small": thesis_small_set,
              "thesis-cells": thesis_cells_set, "offgrid": offgrid_set}


def named_set(name: str) -> list[Case]:
    return NAMED_SETS[check_choice("set", name, NAMED_SETS)]()


def select(cases: list[Case], where: list[str]) -> list[Case]:
    """The cases matching every COLUMN=V1[,V2...] condition (values compared as the column's type)."""
    for condition in where:
        column, sep, values = condition.partition("=")
        column = column.strip()
        if not sep or column not in FIELDS:
            raise CaseError(f"--where {condition!r}: expected COLUMN=V1[,V2...] with COLUMN one of {', '.join(FIELDS)}")
        kind = type(getattr(cases[0], column)) if cases else str
        try:
            wanted = {kind(float(v)) if kind in (int, float) else v.strip() for v in values.split(",")}
        except ValueError:
            raise CaseError(f"--where {condition!r}: {values!r} are not values of {column}") from None
        cases = [c for c in cases if getattr(c, column) in wanted]
    return cases


def with_reps(cases: list[Case], reps: int | None) -> list[Case]:
    """The cases with both repetition counts set to reps (None: unchanged)."""
    if reps is None:
        return cases
    try:
        check_int("reps", reps, 1, MAX_REPS)
    except ValueError as err:
        raise CaseError(f"--reps: {err}") from None
    return [replace(c, reps_rings=reps, reps_window=reps) for c in cases]
