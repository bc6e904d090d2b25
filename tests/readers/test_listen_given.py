"""sensorframes.listen checks what the user states as read_log does (issue 28: one validation,
log.given.given_facts), before it listens: a value that cannot be meant is refused naming its keyword."""

from __future__ import annotations

import pytest

import sensorframes as sf


@pytest.mark.parametrize("keywords, named", [
    ({"accel_sign": "sideways"}, "accel_sign"), ({"location": (95.0, 8.5)}, "location"),
    ({"axes": "NNU"}, "axes"), ({"mag_axes": "x,x,z"}, "mag_axes"), ({"date": "2024-13-01"}, "date"),
    ({"gyro_units": "furlongs"}, "gyro_units"),
])
def test_a_stated_fact_that_cannot_be_meant_is_refused_before_listening(keywords, named):
    # nothing is sent to the server: without the check the source would listen out its (short) duration
    # and end with no rows and no error
    with pytest.raises(ValueError, match=named):
        list(sf.listen("sensor-logger://127.0.0.1:0", duration=0.3, **keywords))
    with pytest.raises(ValueError, match=named):
        sf.read_log(__file__, **keywords)  # the same refusal as a file's
