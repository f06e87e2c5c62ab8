"""Drivers against the fake chips under MicroPython, checked with the datasheets' examples."""
import pytest

from tests.test_firmware_support import run_check


@pytest.fixture(scope="module")
def r():
    return run_check("drivers_check", heap="512K")


def test_sht4x_crc8_datasheet_examples(r):
    assert r["crc8_beef"] == 0x92  # SHT4x datasheet, section 4.4
    assert r["crc8_0000"] == 0x81


def test_sht4x_integer_conversions_match_the_formula(r):
    assert r["sht_t_max_err"] < 2 ** -16 * 1.01  # exact within one LSB of 2**-16
    assert r["sht_rh_max_err"] < 2 ** -16 * 1.01
    assert r["sht_t_6666"] == pytest.approx(-45 + 175 * 0x6666 / 65535, abs=2e-5)
    assert r["sht_rh_0"] == 0.0 and r["sht_rh_ffff"] == 100.0  # clipped, as the datasheet advises


def test_sht4x_measurement_timing_crc_and_absence(r):
    assert r["sht_early_read"] == 5  # NACK (EIO) while measuring
    assert r["sht_read"] == 0
    assert r["sht_t"] == pytest.approx(23.5, abs=0.003)
    assert r["sht_rh"] == pytest.approx(41.0, abs=0.002)
    assert r["sht_second_read"] == 5
    assert r["sht_crc_fault"] == 1  # CRC_ERROR
    assert r["sht_removed"] == 5


def test_max31856_register_decoding_datasheet_table(r):
    for text, value in r["tc_decode"].items():
        assert value == float(text)
    assert r["tc_cj_25"] == 25.0
    assert r["tc_cj_m55"] == -55.0


def test_max31856_configuration_and_readings(r):
    assert r["tc_before_init"] == 2  # LOST: power-on CR1 is type K, not the configured type T
    assert r["tc_cr0"] == 0x80 | 0x10 | 0x01  # auto conversion, open-circuit detection, 50 Hz
    assert r["tc_cr1"] == 0x07  # type T, no averaging
    assert r["tc_mask"] == 0xFF
    assert r["tc0"] == [0, 25.0, 24.5]
    assert r["tc1"] == [0, -40.25]


def test_max31856_faults(r):
    assert r["tc_open"] == [1, 1]  # FAULT with the OPEN bit
    assert r["tc_removed"] == 2  # MISO pulled high: configuration does not read back
    assert r["tc_back_unconfigured"] == 2
    assert r["tc_reinit"] == [0, 30.0]


def test_max31865_callendar_van_dusen(r):
    assert r["rtd_r_0"] == pytest.approx(100.0)
    assert r["rtd_r_100"] == pytest.approx(138.5055, abs=1e-4)  # IEC 60751 table
    assert r["rtd_r_m100"] == pytest.approx(60.2558, abs=1e-4)
    assert r["rtd_code_8192"] == pytest.approx(0.0, abs=1e-4)  # datasheet: 0 C at R_ref 400
    assert r["rtd_table_max_err"] < 0.002  # integer interpolation against the exact inverse


def test_max31865_reading_and_faults(r):
    assert r["rtd_config"] == 0x80 | 0x40 | 0x10 | 0x01  # VBIAS, auto, 3-wire, 50 Hz
    assert r["rtd_read"][0] == 0
    assert r["rtd_read"][1] == pytest.approx(21.5, abs=0.04)  # one code is 0.034 C at 430 Ohm
    assert r["rtd_open"] == [1, 0x80]  # high threshold fault
    assert r["rtd_after_clear_fault_reg"] == 0
    assert r["rtd_recovered"] == 0


def test_ads1115(r):
    assert r["ads_config_word"] == 0xC3E3  # OS, AIN0/GND, +-4.096 V, single shot, 860 SPS
    assert r["ads_busy_polls"] == 1
    assert r["ads_counts"] == [8000, 20000, -800, 32767]  # 125 uV per count, clipped
    assert r["ads_volts_7fff"] == pytest.approx(4.096 * 32767 / 32768)
    assert r["ads_nack"] == 5


def test_bmp280_datasheet_example(r):
    # BMP280 datasheet section 8.2: 25.08 C, 100653.27 Pa (double-precision formula)
    assert r["bmp_float_t"] == pytest.approx(25.08, abs=0.005)
    assert r["bmp_float_p"] == pytest.approx(100653.27, abs=0.01)
    assert r["bmp_lut_t"] == pytest.approx(r["bmp_float_t"], abs=0.001)
    assert r["bmp_lut_p"] == pytest.approx(r["bmp_float_p"], abs=0.5)
    assert r["bmp_roundtrip_max_err_pa"] < 1.0
    assert r["bmp_id"] == 0x58 and r["bmp_ctrl"] == 0x57
    assert r["bmp_first"] == 1  # NOT_READY: reset values 0x80000
    assert r["bmp_after_reset"] == 2  # LOST


def test_lookup_tables(r):
    assert r["lut_linear_max_err"] < 2e-4
    assert r["lut_poly_max_err"] < 2e-4
    assert r["lut_poly_max_intermediate_log2"] <= 29  # 31-bit small ints on the RP2040
    assert r["lut_clamp_lo"] and r["lut_clamp_hi"]
    assert r["lut_too_steep"] == "ValueError"
