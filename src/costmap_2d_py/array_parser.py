"""Parse "[[1.0, 2.0], [3.3, 4.4, 5.5], ...]" strings as costmap_2d's parseVVF does.

The reference reads the string through a std::stringstream: it peeks one
character at a time, and at nesting depth 2 hands the stream to
`operator>>(float&)`. To give the same lists and the same error texts for
every input, this module re-creates both parts: the peek loop, and the
character rules libstdc++'s num_get uses to take a float (sign, digits, one
decimal point, an exponent only after a digit), followed by strtof's
conversion to single precision. The text is never evaluated as Python.
"""

from fractions import Fraction

import numpy as np

# what `>>` skips before a number (isspace in the "C" locale)
_STREAM_WHITESPACE = " \t\n\v\f\r"
_DIGITS = "0123456789"
_FLT_MAX = float(np.finfo(np.float32).max)
_TWO_POW_128 = 2.0 ** 128


def _round_to_float32(text):
    """The float32 nearest to the decimal `text`, ties to even (strtof).

    Rounding first to double and then to float32 can go wrong only when the
    double lands exactly on the midpoint of two float32 neighbours; that case
    is settled with exact rational arithmetic.
    """
    as_double = float(text)
    with np.errstate(over="ignore"):
        nearest = np.float32(as_double)
    if float(nearest) == as_double or as_double != as_double:
        return float(nearest)
    if np.isinf(nearest):
        below, above = _FLT_MAX, _TWO_POW_128
        if as_double < 0:
            below, above = -_TWO_POW_128, -_FLT_MAX
    elif float(nearest) > as_double:
        below = float(np.nextafter(nearest, np.float32(-np.inf)))
        above = float(nearest)
    else:
        below = float(nearest)
        above = float(np.nextafter(nearest, np.float32(np.inf)))
    if (below + above) / 2.0 != as_double:
        return float(nearest)
    exact = Fraction(text)
    if exact > Fraction(as_double):
        chosen = above
    elif exact < Fraction(as_double):
        chosen = below
    else:
        return float(nearest)
    if abs(chosen) == _TWO_POW_128:
        return float(np.copysign(np.inf, chosen))
    return chosen


def _extract_float(text, pos):
    """Emulate `stream >> float` starting at `pos`.

    Returns (value, new_pos, ok, at_eof): ok is False when the stream would
    set failbit (nothing usable, or an overflow to infinity); at_eof is True
    when the stream ran into the end of the text.
    """
    n = len(text)
    while pos < n and text[pos] in _STREAM_WHITESPACE:
        pos += 1
    if pos >= n:
        return 0.0, pos, False, True
    start = pos
    if text[pos] in "+-":
        pos += 1
    found_mantissa = False
    found_dec = False
    found_sci = False
    exponent_digits = 0
    mantissa_digits = 0
    at_eof = False
    while True:
        if pos >= n:
            at_eof = True
            break
        c = text[pos]
        if c in _DIGITS:
            found_mantissa = True
            if found_sci:
                exponent_digits += 1
            else:
                mantissa_digits += 1
        elif c == "." and not found_dec and not found_sci:
            found_dec = True
        elif c in "eE" and not found_sci and found_mantissa:
            found_sci = True
            pos += 1
            if pos >= n:
                at_eof = True
                break
            if text[pos] in "+-":
                pos += 1
                continue
            continue
        else:
            break
        pos += 1
    taken = text[start:pos]
    # strtof must consume every character taken, else the stream fails
    if mantissa_digits == 0 or (found_sci and exponent_digits == 0):
        return 0.0, pos, False, at_eof
    value = _round_to_float32(taken.replace("E", "e"))
    if value in (np.inf, -np.inf):
        return (_FLT_MAX if value > 0 else -_FLT_MAX), pos, False, at_eof
    return value, pos, True, at_eof


def parse_vvf(text):
    """Parse a vector of vectors of floats.

    Returns (result, error): result is a list of lists of Python floats, each
    holding a float32 value; error is "" on success, else the reference's
    message. Like the reference, the lists parsed before an error are
    returned with it.
    """
    result = []
    depth = 0
    current = []
    pos = 0
    n = len(text)
    while pos < n:
        c = text[pos]
        if c == "[":
            depth += 1
            if depth > 2:
                return result, "Array depth greater than 2"
            pos += 1
            current = []
        elif c == "]":
            depth -= 1
            if depth < 0:
                return result, "More close ] than open ["
            pos += 1
            if depth == 1:
                result.append(current)
        elif c in ", \t":
            pos += 1
        else:
            if depth != 2:
                return result, "Numbers at depth other than 2. Char was '%s'." % c
            value, pos, ok, at_eof = _extract_float(text, pos)
            if ok:
                current.append(value)
            if not ok or at_eof:
                # a failed or end-of-text extraction stops the stream loop
                break
    if depth != 0:
        return result, "Unterminated vector string."
    return result, ""
