"""feet.toml: exact round trip, units in comments, strict validation naming the key."""

import re

import numpy as np
import pytest

from gaitfd.contact.feet_toml import format_feet_toml, read_feet_toml, write_feet_toml
from gaitfd.contact.foot import ContactParams, Feet, default_feet
from gaitfd.errors import UserError
from gaitfd.model.human import generic_human

MODEL = generic_human()


def calibrated_feet():
    rng = np.random.default_rng(3)
    base = default_feet(MODEL, ContactParams(k_h=1.234567e5, a_h=1.5e6, n_sole_points=48))
    return Feet(base.r.with_ordinates(base.r.y + rng.normal(0, 1e-3, 10)),
                base.l.with_ordinates(base.l.y + rng.normal(0, 1e-3, 10)), base.params)


def test_round_trip_is_exact(tmp_path):
    feet = calibrated_feet()
    path = write_feet_toml(tmp_path / "feet.toml", feet, ["calibrated by GA", "seed 7"])
    back = read_feet_toml(path)
    assert back == feet
    assert back.r == feet.r and back.l == feet.l and back.params == feet.params
    np.testing.assert_array_equal(back.l.coefs, feet.l.coefs)
    text = path.read_text()
    assert "# calibrated by GA" in text and "# seed 7" in text
    for unit in ("N/m^(3h)", "N*s/m^4", "m/s", "# m, foot frame"):
        assert unit in text
    assert re.search(r"^n_sole_points = 48\b", text, re.M)


def base_text():
    return format_feet_toml(default_feet(MODEL))


@pytest.mark.parametrize("edit, key", [
    (lambda t: t.replace("k_h = 100000.0", "k_h = -1.0"), "contact.k_h"),
    (lambda t: t.replace("h = 0.79", "h = \"0.79\""), "contact.h"),
    (lambda t: t.replace("mu_f = 0.34", "mu_f = true"), "contact.mu_f"),
    (lambda t: t.replace("v_s = 0.034", "v_s = 0.0"), "contact.v_s"),
    (lambda t: t.replace("n_sole_points = 50", "n_sole_points = 50.0"), "contact.n_sole_points"),
    (lambda t: t.replace("a_h = 2000000.0", "a_hh = 2000000.0"), "contact.a_hh"),
    (lambda t: re.sub(r"^a_h = .*$", "", t, flags=re.M), "contact.a_h"),
    (lambda t: t.replace("[feet.l]", "[feet.left]"), "feet.left"),
    (lambda t: t + "\nextra = 1\n", "extra"),
    (lambda t: t.replace("[contact]", "[contacts]"), "contacts"),
    (lambda t: re.sub(r"(\[feet\.r\].*\n)x = \[", r"\1x = [0.3, ", t), "feet.r.y"),
    (lambda t: re.sub(r"(\[feet\.r\].*\n)x = \[[^,]+, ", r"\1x = [0.5, ", t), "feet.r.x"),
    (lambda t: re.sub(r"(\[feet\.l\].*\n.*\n)y = \[[^,]+, ", r'\1y = ["a", ', t), "feet.l.y[0]"),
    (lambda t: re.sub(r"(\[feet\.l\].*\n.*\n)y = \[[^\]]*\]", r"\1y = 3.0", t), "feet.l.y"),
    (lambda t: re.sub(r"(\[feet\.l\].*\n)x = \[[^\]]*\]", r"\1x = [0, 1, 2]", t), "feet.l.x"),
    (lambda t: re.sub(r"(\[feet\.l\].*\n.*\n)y = .*\n", r"\1", t), "feet.l.y"),
])
def test_validation_names_the_key(tmp_path, edit, key):
    text = edit(base_text())
    path = tmp_path / "feet.toml"
    path.write_text(text)
    with pytest.raises(UserError) as err:
        read_feet_toml(path)
    assert str(path) in str(err.value)
    assert key in err.value.what, err.value.what


def test_bad_files(tmp_path):
    with pytest.raises(UserError, match="not found"):
        read_feet_toml(tmp_path / "missing.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("[contact\nk_h = 1\n")
    with pytest.raises(UserError, match="not valid TOML"):
        read_feet_toml(bad)
    nonfinite = tmp_path / "nan.toml"
    nonfinite.write_text(base_text().replace("k_h = 100000.0", "k_h = nan"))
    with pytest.raises(UserError, match="contact.k_h: must be finite"):
        read_feet_toml(nonfinite)
