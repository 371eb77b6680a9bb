"""Options removed from the model because no measurement kept them (docs/model.md#removed): asking for one is a
plain configuration error, and a stored model that used one is refused rather than run as another model."""
import pytest

import warp_sph as ws
from warp_sph import cli
from warp_sph.model import REMOVED_FIELDS

REMOVED_SETTINGS = ["shifting_walls_in_sum=1", "shifting_terms_form=difference", "pst_spacing=local",
                    "interface_repulsion=weighted"]


@pytest.mark.parametrize("setting", REMOVED_SETTINGS)
def test_set_of_a_removed_field_is_an_unknown_field(tmp_path, capsys, setting):
    rc = cli.main(["run", "dam_break_2d", "--device", "cpu", "--resolution", "16", "--t-end", "0.001", "--set",
                   setting, "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err
    assert rc == 2 and "Traceback" not in err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("warp-sph: error: ")
    assert f"unknown parameter {setting.split('=')[0]!r}" in lines[0]
    with pytest.raises(ws.ConfigError, match="unknown Model field"):
        ws.Model().replace(**{setting.split("=")[0]: True})


def test_clamped_surface_pressure_is_refused():
    with pytest.raises(ws.ConfigError, match="'switch' or 'plus'"):
        ws.Model(surface_pressure="clamp")


def test_stored_model_with_a_removed_option():
    d = ws.Model().to_dict()
    # the behaviour the model keeps loads as before (older snapshots store these fields)
    assert ws.Model.from_dict({**d, **REMOVED_FIELDS}) == ws.Model.from_dict(d)
    with pytest.raises(ws.ConfigError, match="shifting_walls_in_sum"):
        ws.Model.from_dict({**d, "shifting_walls_in_sum": False})
    with pytest.raises(ws.ConfigError, match="pst_spacing"):
        ws.Model.from_dict({**d, "pst_spacing": "local"})
