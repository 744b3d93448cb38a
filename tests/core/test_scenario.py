"""Scenarios: defaults, files, and refusals that name the key and its range."""
import pytest

from tti_core.physics.scenario import Scenario, load_scenario, scenario_from_mapping


def test_default_is_the_thesis_demo_cell():
    s = Scenario()
    assert (s.intensity_mw_sr, s.velocity_mps, s.start_range_m, s.atmosphere) == (50.0, 500.0, 4500.0, 5)
    # 4500 m -> 100 m at 500 m/s is 8.8 s: 881 frames at 100 Hz
    assert s.n_frames == 881


def test_start_tti_sets_the_start_range():
    assert Scenario(velocity_mps=250.0, start_tti_s=8.0).start_range_m_effective == 2000.0


def test_file_values_override_and_ints_become_floats(tmp_path):
    path = tmp_path / "s.yaml"
    path.write_text("velocity_mps: 750\nazimuth_deg: 30\natmosphere: 0\narena: maritime\n")
    s = load_scenario(path)
    assert s.velocity_mps == 750.0 and isinstance(s.velocity_mps, float)
    assert s.arena == "maritime" and s.atmosphere == 0


@pytest.mark.parametrize("values,message", [
    ({"velocity_mps": -5.0}, "velocity_mps = -5 is out of range: accepted 0 < velocity_mps <= 5000 m/s"),
    ({"intensity_mw_sr": float("nan")}, "intensity_mw_sr = nan is not finite"),
    ({"arena": "swamp"}, "arena = 'swamp' is not accepted"),
    ({"atmosphere": 28}, "atmosphere = 28 is out of range"),
    ({"elevation_deg": 91.0}, "elevation_deg = 91 is out of range"),
    ({"n_pixels": 4}, "n_pixels = 4 is out of range"),
    ({"start_range_m": 50.0}, "must exceed stop_range_m"),
    ({"colour": "red"}, "unknown scenario key(s): colour"),
])
def test_bad_values_are_refused_by_name(values, message):
    with pytest.raises(ValueError, match=message.replace("(", r"\(").replace(")", r"\)")):
        scenario_from_mapping(values)


def test_unreadable_file_names_the_file(tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text("- not\n- a mapping\n")
    with pytest.raises(ValueError, match="bad.yaml: expected a mapping"):
        load_scenario(path)


def test_the_atmosphere_is_labelled_by_preset_or_by_its_values():
    assert Scenario(atmosphere=5).atmosphere_label == "preset 5"
    explicit = Scenario(atmosphere=0, ozone_ppb=25.0, visibility_km=12.0, arena="rural")
    assert explicit.atmosphere_label == "ozone 25 ppb, visibility 12 km, rural"


def test_a_start_whose_first_frame_leaves_the_table_is_refused_not_crashed():
    """Frame 0 integrates from one frame period before its end: a start at the table's very reach
    would render ranges beyond it (it raised from deep in the renderer); the simulation refuses it
    and says which start it accepts, and renders frame 0 from that start."""
    from tti_core.physics.scattering_tables import table_for
    from tti_core.physics.simulation import Simulation

    base = {"velocity_mps": 20.0, "atmosphere": 1, "n_pixels": 16, "stop_range_m": 9000.0}
    reach_m = table_for(Scenario(**base, start_range_m=9500.0).make_atmosphere()).max_range_m
    with pytest.raises(ValueError, match="beyond this atmosphere's scattering table: accepted start_range_m <= "):
        Simulation(Scenario(**base, start_range_m=reach_m))
    accepted = reach_m - 20.0 * Scenario().frame_period_s
    frame = Simulation(Scenario(**base, start_range_m=accepted)).frame(0)
    assert frame.counts.shape == (6, 16, 16)
