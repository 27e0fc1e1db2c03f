"""The course's text log: parsing, errors that name the line, writing back."""

from __future__ import annotations

import math
import re
import struct

import numpy as np
import pytest

from conftest import STAGES, make_record
from mapkit.core import course_log
from mapkit.core.course_log import LogFormatError, format_record, parse_log, parse_log_text, write_log

GOOD = (
    "8, 868000000, odom, -0.99, -0.5, -0.001, 5.0e-05, 0.0038, -0.015, 0.9998; "
    "0, 870000000, base_scan, 0.0, 6.28318977356, 0.07059764117, 0.0, 0.0, 0.119999997318, 3.5, "
    "[2.86 inf nan 0.0 3.5], []"
)


def test_parse_good_line_reads_every_field():
    (record,) = parse_log_text(GOOD)
    assert (record.odom_seq, record.odom_stamp_ns, record.odom_frame) == (8, 868000000, "odom")
    assert record.position == (-0.99, -0.5, -0.001)
    assert record.orientation == (5.0e-05, 0.0038, -0.015, 0.9998)
    assert (record.scan_seq, record.scan_stamp_ns, record.scan_frame) == (0, 870000000, "base_scan")
    assert record.angle_increment == 0.07059764117
    assert record.range_min == 0.119999997318 and record.range_max == 3.5
    assert record.ranges[0] == 2.86 and math.isinf(record.ranges[1]) and math.isnan(record.ranges[2])
    assert record.ranges.tolist()[3:] == [0.0, 3.5]
    assert record.intensities.size == 0


def test_parse_line_without_intensities():
    (record,) = parse_log_text(GOOD.rsplit(", []", 1)[0])
    assert record.ranges.size == 5 and record.intensities.size == 0


def test_parse_intensities_and_empty_ranges():
    (record,) = parse_log_text(GOOD.replace("[2.86 inf nan 0.0 3.5], []", "[], [1 2]"))
    assert record.ranges.size == 0
    assert record.intensities.tolist() == [1.0, 2.0]


def test_parse_skips_blank_lines_and_numbers_lines_from_one():
    records = parse_log_text("\n" + GOOD + "\n\n" + GOOD + "\n")
    assert [r.line for r in records] == [2, 4]


def test_parse_empty_text_gives_no_records():
    assert parse_log_text("") == []


@pytest.mark.parametrize(
    ("broken", "message"),
    [
        (GOOD.replace(";", ","), "missing ';'"),
        (GOOD.replace("; 0,", "; 0; 0,"), "2 ';' on one line"),
        (GOOD.replace("-0.5, ", ""), "odometry has 9 fields, expected 10"),
        (GOOD.replace("0.0038", "abc"), "odometry field 'qy' is not a number: 'abc'"),
        (GOOD.replace("868000000", "8.5"), "odometry field 'stamp' is not a whole number: '8.5'"),
        (GOOD.replace("3.5, [", "[").replace("0.0, 0.0, 0.1199", "0.0, 0.1199"), "scan has 8 fields before the ranges"),
        (GOOD.replace("6.28318977356", "x"), "scan field 'angle_max' is not a number: 'x'"),
        (GOOD.replace("[2.86", "2.86"), "missing '[' before the scan's ranges"),
        (GOOD.replace("3.5], []", "3.5"), "unclosed '[' in the scan's ranges"),
        (GOOD.replace("nan 0.0", "nan zero"), "range 3 is not a number: 'zero'"),
        (GOOD.replace(", []", ", [1 q]"), "intensity 1 is not a number: 'q'"),
        (GOOD + " extra", "unexpected text after the intensities"),
        (GOOD.replace(" odom,", " ,"), "odometry field 'frame' is empty"),
    ],
)
def test_parse_malformed_line_names_file_line_and_field(broken, message):
    with pytest.raises(LogFormatError) as caught:
        parse_log_text(GOOD + "\n" + broken + "\n", source="run.txt")
    assert str(caught.value).startswith("run.txt:2: ")
    assert message in str(caught.value)


def test_parse_extra_number_in_one_line_and_one_fewer_in_the_next_is_refused():
    extra = GOOD.replace("-0.001,", "-0.001, 7.0,")
    fewer = GOOD.replace("-0.001,", "")
    with pytest.raises(LogFormatError, match=r"^run\.txt:1: odometry has 11 fields, expected 10"):
        parse_log_text(extra + "\n" + fewer + "\n", source="run.txt")


def test_parse_two_numbers_in_one_field_are_refused():
    with pytest.raises(LogFormatError, match=r"odometry field 'px' is not a number: '-0.99 -0.5'"):
        parse_log_text(GOOD.replace("-0.99, -0.5, -0.001", "-0.99 -0.5, , -0.001"))


@pytest.mark.parametrize("blank", ["[]", "[ ]", "[   ]"])
def test_parse_blank_ranges_are_empty_not_minus_one(blank):
    line = GOOD.replace("[2.86 inf nan 0.0 3.5]", blank)
    records = parse_log_text(line + "\n" + line)
    assert [r.ranges.size for r in records] == [0, 0]


@pytest.mark.parametrize(
    ("broken", "message"),
    [
        (GOOD.replace("[2.86", "[1_0"), "range 0 is not a number: '1_0'"),
        (GOOD.replace("868000000", "868_000_000"), "odometry field 'stamp' is not a whole number: '868_000_000'"),
        (GOOD.replace("base_scan", "base scan"), "scan field 'frame' has a space in it: 'base scan'"),
    ],
)
def test_parse_refuses_what_only_python_float_or_int_would_read(broken, message):
    with pytest.raises(LogFormatError, match=re.escape(message)):
        parse_log_text(broken)


def test_parse_log_reports_path_of_binary_file(tmp_path):
    path = tmp_path / "bad.txt"
    path.write_bytes(b"\xff\xfe\x00")
    with pytest.raises(LogFormatError, match=r"bad\.txt: not a text file"):
        parse_log(path)


def test_write_then_parse_gives_the_same_records(tmp_path):
    records = [make_record(ranges=[1.25, float("inf"), float("nan"), 0.5], line=n) for n in (1, 2)]
    path = tmp_path / "case.txt"
    write_log(path, records)
    again = parse_log(path)
    for before, after in zip(records, again, strict=True):
        assert format_record(before) == format_record(after)
        np.testing.assert_array_equal(before.ranges, after.ranges)


def test_write_log_leaves_old_file_when_a_record_is_bad(tmp_path):
    path = tmp_path / "case.txt"
    path.write_text("old\n")
    with pytest.raises(AttributeError):
        write_log(path, [make_record(), None])
    assert path.read_text() == "old\n"
    assert [p.name for p in tmp_path.iterdir()] == ["case.txt"]


@pytest.mark.parametrize("stage", STAGES)
def test_official_log_round_trips_byte_for_byte(official, stage):
    path = official / "txt" / f"stage_{stage}.txt"
    records = parse_log(path)
    assert len(records) > 500
    text = "".join(format_record(r) + "\n" for r in records)
    assert text == path.read_text()


def test_damaged_lines_parse_or_raise_log_format_error_never_another_error():
    rng = np.random.default_rng(5)
    alphabet = list(" ,;[]0123456789.-+einfa_x\t")
    for _ in range(800):
        chars = list(GOOD)
        for _ in range(rng.integers(1, 4)):
            at = int(rng.integers(0, len(chars)))
            action = rng.integers(0, 3)
            if action == 0:
                del chars[at]
            elif action == 1:
                chars.insert(at, str(rng.choice(alphabet)))
            else:
                chars[at] = str(rng.choice(alphabet))
        text = "".join(chars)
        try:
            records = parse_log_text(GOOD + "\n" + text)
        except LogFormatError as error:
            assert str(error).startswith("<log>:2: ") and len(str(error)) > len("<log>:2: ")
        else:
            # What is accepted is a whole line: written back, it reads the same.
            assert len(records) == 2
            again = parse_log_text(format_record(records[1]))[0]
            assert format_record(again) == format_record(records[1])


@pytest.mark.parametrize(
    ("token", "value"), [("+1.5", 1.5), ("Infinity", math.inf), ("-inf", -math.inf), ("1e-3", 1e-3), (".5", 0.5)]
)
def test_parse_reads_common_number_spellings(token, value):
    (record,) = parse_log_text(GOOD.replace("[2.86", f"[{token}"))
    assert record.ranges[0] == value


@pytest.mark.parametrize(
    ("broken", "message"),
    [
        (GOOD.replace("0.9998", " "), "odometry field 'qw' is not a number: ''"),
        (GOOD.replace(" 3.5, [", " , ["), "scan field 'range_max' is not a number: ''"),
        (GOOD.replace("-0.99", "\t"), "odometry field 'px' is not a number: ''"),
    ],
)
def test_parse_blank_number_field_is_refused_not_read_as_minus_one(broken, message):
    with pytest.raises(LogFormatError, match=re.escape(message)):
        parse_log_text(broken)


def test_parse_refuses_a_bracket_in_the_odometry_frame():
    with pytest.raises(LogFormatError, match=re.escape("odometry field 'frame' has a bracket in it: 'od[om'")):
        parse_log_text(GOOD.replace(" odom,", " od[om,"))


def test_parse_names_the_first_line_that_is_wrong():
    bad_number = GOOD.replace("0.0038", "abc")
    no_semicolon = GOOD.replace(";", ",")
    with pytest.raises(LogFormatError, match=r"^run\.txt:2: odometry field 'qy' is not a number: 'abc'$"):
        parse_log_text(GOOD + "\n" + bad_number + "\n" + no_semicolon, source="run.txt")


def numpy_bits(token: str) -> bytes:
    """The double numpy's text reader reads from ``token``, as bytes."""
    return np.fromstring(token, sep=" ").tobytes()


@pytest.mark.parametrize(
    "token",
    ["-nan", "nan(7)", "NaN", "+inf", "-Infinity", "1e500", "-0.0", "1e-400", "4.9e-324", ".5", "5.", "+.5e-3", "1E5"],
)
@pytest.mark.parametrize("field", ["-0.99", "0.119999997318"])  # px of the odometry, range_min of the scan
def test_header_numbers_read_as_numpys_reader_does(token, field):
    (record,) = parse_log_text(GOOD.replace(field, token))
    read = record.position[0] if field == "-0.99" else record.range_min
    assert struct.pack("<d", read) == numpy_bits(token)


def test_header_decimals_read_bit_for_bit_as_numpys_reader_does():
    rng = np.random.default_rng(11)
    for _ in range(300):
        digits = "".join(rng.choice(list("0123456789"), size=int(rng.integers(1, 25))))
        point = int(rng.integers(0, len(digits) + 1))
        token = f"{rng.choice(['', '-', '+'])}{digits[:point]}.{digits[point:]}e{int(rng.integers(-330, 330))}"
        (record,) = parse_log_text(GOOD.replace("0.0038", token).replace("6.28318977356", token))
        assert struct.pack("<d", record.orientation[1]) == numpy_bits(token), token
        assert struct.pack("<d", record.angle_max) == numpy_bits(token), token


def test_parse_takes_any_whitespace_around_fields_and_between_list_items():
    spaced = GOOD.replace("-0.99,", "-0.99\u00a0,").replace(" 870000000", "\u2003870000000")
    spaced = spaced.replace("[2.86 inf", "[2.86\t\u00a0inf")
    (record,) = parse_log_text(spaced)
    assert format_record(record) == format_record(parse_log_text(GOOD)[0])


def test_the_reading_for_numpy_before_2_3_gives_the_same_records_and_errors(monkeypatch, official):
    # numpy >= 2.3 raises at a token it cannot read; the way of reading for older numpy runs on it too.
    text = (official / "txt" / "stage_1.txt").read_text()

    def values(records):
        return [(*record[:16], record.ranges.tobytes(), record.intensities.tobytes()) for record in records]

    expected = values(parse_log_text(text))
    monkeypatch.setattr(course_log, "_READER_RAISES", False)
    assert values(parse_log_text(text)) == expected
    (record,) = parse_log_text(GOOD)
    assert record.ranges[0] == 2.86 and math.isnan(record.ranges[2]) and record.ranges.size == 5
    for good, bad, message in [
        ("nan 0.0", "nan zero", "range 3"),
        ("[2.86", "[1_0", "range 0"),
        ("[2.86", "[2.86,", "range 0"),
    ]:
        with pytest.raises(LogFormatError, match=f"{message} is not a number"):
            parse_log_text(GOOD.replace(good, bad))


def test_scan_value_fields_are_the_seven_numbers_between_frame_and_ranges():
    names = ("angle_min", "angle_max", "angle_increment", "time_increment", "scan_time", "range_min", "range_max")
    assert course_log.SCAN_VALUE_FIELDS == names
    assert make_record().scan_values() == tuple(getattr(make_record(), name) for name in names)
