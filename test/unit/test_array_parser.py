"""Tests of array_parser.parse_vvf (costmap_2d array_parser.cpp).

The first four are the reference's array_parser_test.cpp; the others pin the
stream semantics the reference inherits from std::stringstream.
"""

import numpy as np

from costmap_2d_py.array_parser import parse_vvf


def f32(value):
    return float(np.float32(value))


# --------------------------------------------------------------------------
# array_parser_test.cpp


def test_array_parser_test_basic_operation():
    vvf, error = parse_vvf("[[1, 2.2], [.3, -4e4]]")
    assert len(vvf) == 2
    assert len(vvf[0]) == 2
    assert len(vvf[1]) == 2
    assert vvf[0][0] == f32(1.0)
    assert vvf[0][1] == f32(2.2)
    assert vvf[1][0] == f32(0.3)
    assert vvf[1][1] == f32(-40000.0)
    assert error == ""


def test_array_parser_test_missing_open():
    _, error = parse_vvf("[1, 2.2], [.3, -4e4]]")
    assert error != ""


def test_array_parser_test_missing_close():
    _, error = parse_vvf("[[1, 2.2], [.3, -4e4]")
    assert error != ""


def test_array_parser_test_wrong_depth():
    _, error = parse_vvf("[1, 2.2], [.3, -4e4]")
    assert error != ""


# --------------------------------------------------------------------------
# error texts and partial results


def test_error_texts():
    assert parse_vvf("[1, 2.2], [.3, -4e4]]") == ([], "Numbers at depth other than 2. Char was '1'.")
    assert parse_vvf("[[1, 2.2], [.3, -4e4]") == ([[f32(1.0), f32(2.2)], [f32(0.3), f32(-4e4)]],
                                                 "Unterminated vector string.")
    assert parse_vvf("[[[1]]]") == ([], "Array depth greater than 2")
    assert parse_vvf("[[1, 2]]]") == ([[1.0, 2.0]], "More close ] than open [")
    assert parse_vvf("x") == ([], "Numbers at depth other than 2. Char was 'x'.")
    # only ',', ' ' and '\t' are skipped outside numbers
    assert parse_vvf("[[1, 2],\n[3, 4]]") == ([[1.0, 2.0]], "Numbers at depth other than 2. Char was '\n'.")


def test_empty_and_blank_strings_are_not_errors():
    assert parse_vvf("") == ([], "")
    assert parse_vvf("[]") == ([], "")
    assert parse_vvf("  \t ") == ([], "")
    assert parse_vvf("[[]]") == ([[]], "")


def test_values_are_single_precision():
    vvf, error = parse_vvf("[[0.1, 0.2, 1e-3, 123456789]]")
    assert error == ""
    assert vvf == [[f32(0.1), f32(0.2), f32(1e-3), f32(123456789.0)]]
    assert vvf[0][0] == 0.10000000149011612


def test_number_syntax_of_the_stream():
    # a sign only starts a number: "1-2" is two numbers
    assert parse_vvf("[[1-2]]") == ([[1.0, -2.0]], "")
    # leading zeros, a bare trailing point, an explicit plus, capital E
    assert parse_vvf("[[007, 5., +2, 1E2, 2e+1, 3e-1]]") == ([[7.0, 5.0, 2.0, 100.0, 20.0, f32(0.3)]], "")
    # inside a vector, newlines are skipped by the number extraction itself
    assert parse_vvf("[[1,\n2]]") == ([[1.0, 2.0]], "")


def test_bad_numbers_stop_the_parse():
    # '>>' fails: the loop ends at depth 2, so the string is "unterminated"
    assert parse_vvf("[[1, abc]]") == ([], "Unterminated vector string.")
    assert parse_vvf("[[1, 2], [1e]]") == ([[1.0, 2.0]], "Unterminated vector string.")
    assert parse_vvf("[[., 1]]") == ([], "Unterminated vector string.")
    assert parse_vvf("[[inf]]") == ([], "Unterminated vector string.")
    # a value beyond float range fails too (libstdc++ turns the overflow into failbit)
    assert parse_vvf("[[1e39]]") == ([], "Unterminated vector string.")
    assert parse_vvf("[[3.4028234e38]]") == ([[float(np.finfo(np.float32).max)]], "")
    # a number that runs to the end of the text stops the loop with it
    assert parse_vvf("[[1, 2") == ([], "Unterminated vector string.")


def test_double_rounding_is_avoided():
    # 1 + 2**-24 + 2**-60 is just above a float32 midpoint; as a double it is
    # exactly the midpoint, which would round down to 1.0
    text = "1.0000000596046447762579867"
    vvf, error = parse_vvf("[[%s]]" % text)
    assert error == ""
    assert vvf[0][0] == 1.0 + 2.0 ** -23
