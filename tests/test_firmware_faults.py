"""Scripted faults of the simulated board, seen on the link: NaN and status on the channels,
STATUS flags, LOG messages, recovery, and the in-process reset."""
import math

from protocol import constants as C
from tests.test_firmware_support import Device, samples


def run(*faults, until=12.0, extra=()):
    args = ["--scenario", "steady", *extra]
    for f in faults:
        args += ["--fault", f]
    with Device(*args) as dev:
        dev.next()
        dev.send(C.T_START)
        return dev.until_time(until)


def at(msgs, group, t0, t1):
    return [m for m in samples(msgs, group) if t0 * 1e6 <= m.t_us < t1 * 1e6]


def logs(msgs):
    return [(m.fields["level"], m.fields["text"]) for m in msgs if m.type == C.T_LOG]


def status(msgs, t0, t1):
    return [m.fields for m in msgs if m.type == C.T_STATUS and t0 * 1e6 <= m.t_us < t1 * 1e6]


def test_open_thermocouple():
    msgs = run("tc_open:5@3-6")
    for m in at(msgs, 1, 3.3, 6.0):
        assert math.isnan(m.fields["values"][5]) and m.fields["status"][5] == C.ST_FAULT
        assert m.fields["status"][4] == C.ST_OK
    for m in at(msgs, 1, 0, 3) + at(msgs, 1, 6.3, 12):
        assert m.fields["status"][5] == C.ST_OK
    assert all(s["fault_flags"] & C.F_THERMOCOUPLE for s in status(msgs, 4.5, 6))
    assert not any(s["fault_flags"] & C.F_THERMOCOUPLE for s in status(msgs, 7.5, 12))
    text = logs(msgs)
    assert (C.LOG_WARNING,
            "Neck back air_temperature: fault (open circuit, thermocouple out of range)") in text
    assert (C.LOG_INFO, "Neck back air_temperature: recovered") in text


def test_i2c_nack_on_an_adc_with_backoff_and_recovery():
    msgs = run("nack:ads1@2-4")
    bad = at(msgs, 0, 2.05, 4.0)
    assert bad and all(m.fields["status"][2] == C.ST_FAULT and m.fields["status"][11] == C.ST_FAULT
                       for m in bad)
    assert all(m.fields["status"][0] == C.ST_OK for m in bad)  # other chips unaffected
    late = at(msgs, 0, 7.0, 12.0)  # backoff is at most 31 cycles (3.1 s)
    assert all(m.fields["status"][2] == C.ST_OK for m in late)
    flags = [s["fault_flags"] for s in status(msgs, 2.5, 4.5)]
    assert all(f & C.F_ANEMOMETER and f & C.F_BUS for f in flags)


def test_sht_crc_error():
    msgs = run("sht_crc@3-5")
    bad = at(msgs, 1, 3.3, 5.0)
    assert bad and all(m.fields["status"][33] == C.ST_FAULT for m in bad)
    assert all(math.isnan(m.fields["values"][33]) for m in bad)
    assert all(m.fields["status"][33] == C.ST_OK for m in at(msgs, 1, 6.5, 12))
    assert any("CRC mismatch" in t for _, t in logs(msgs))
    assert all(s["fault_flags"] & C.F_HUMIDITY for s in status(msgs, 4, 5.5))


def test_sensor_removed_and_plugged_back():
    msgs = run("removed:sht@3-5", "removed:tc9@3-5", "removed:rtd@3-5", until=20)
    bad = at(msgs, 1, 4.0, 5.0)
    for m in bad:
        assert m.fields["status"][9] == C.ST_FAULT
        assert m.fields["status"][32] == C.ST_FAULT
        assert m.fields["status"][33] == C.ST_FAULT
    good = at(msgs, 1, 15, 20)
    assert good and all(m.fields["status"][i] == C.ST_OK for m in good for i in (9, 32, 33, 34))
    # while unplugged it is a fault throughout (not "not ready" between retries)
    assert all(m.fields["status"][33] == C.ST_FAULT for m in at(msgs, 1, 3.5, 5.0))
    text = logs(msgs)
    assert any("does not answer" in t for _, t in text)
    for name in ("Humidity relative_humidity", "Lower back air_temperature",
                 "Operative temperature operative_temperature"):
        assert (C.LOG_INFO, name + ": recovered") in text, (name, text)


def test_reset_restarts_in_process():
    with Device("--scenario", "steady", "--fault", "reset@5", "--ticks-start", "1000") as dev:
        first = dev.next()
        assert first.type == C.T_HELLO and first.seq == 0 and first.t_us == 1000
        dev.send(C.T_START)
        msgs = dev.until(lambda m: m.type == C.T_HELLO)
        hello = msgs[-1]
        assert hello.seq == 0 and hello.t_us < 100000 + 1000  # the clock restarted
        before = samples(msgs, 0)
        assert before[-1].t_us >= 4.9e6 and before[-1].seq > 50
        # the restarted firmware is not streaming until asked again
        dev.send(C.T_PING, (1,))
        assert dev.next().type == C.T_ACK
        dev.handshake()
        dev.send(C.T_START)
        after = dev.until_time(1.0)
        assert samples(after, 0)[0].t_us < 200000
