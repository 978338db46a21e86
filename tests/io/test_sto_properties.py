"""Property test (hypothesis): any table written by write_sto reads back to 1e-8 relative."""

import string

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from gaitfd.io.sto import read_sto, write_sto

names = st.lists(st.text(string.ascii_letters + string.digits + "_", min_size=1, max_size=12),
                 min_size=1, max_size=6, unique=True).filter(lambda ns: "time" not in ns)
values = st.floats(-1e9, 1e9, allow_nan=False, allow_infinity=False)


@settings(max_examples=60, deadline=None)
@given(names, st.integers(1, 20), st.data(), st.booleans())
def test_sto_round_trip(tmp_path_factory, cols, n, data, in_degrees):
    path = tmp_path_factory.mktemp("sto") / "t.sto"
    t = np.cumsum(np.array(data.draw(st.lists(st.floats(1e-4, 1.0), min_size=n, max_size=n))))
    d = np.array(data.draw(st.lists(values, min_size=n * len(cols), max_size=n * len(cols)))).reshape(n, len(cols))
    write_sto(path, t, cols, d, name="prop", in_degrees=in_degrees, units="N")
    back = read_sto(path)
    assert back.names == tuple(cols) and back.in_degrees == in_degrees
    np.testing.assert_allclose(back.time, t, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(back.data, d, rtol=1e-8, atol=1e-300)
