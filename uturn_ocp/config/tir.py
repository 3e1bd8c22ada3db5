"""A strict reader of the tyre property file (``.tir``) of the Magic Formula 6.1 and 6.2.

The format (TNO's MF-Tyre/MF-Swift, as every vehicle-dynamics package writes it): sections
``[NAME]``, lines ``KEY = VALUE``, a value a number or a quoted string, ``$`` and ``!`` start a
comment (outside quotes), ``!:`` header lines are comments too. A ``.tir`` is data: it is
read from a regular file of at most :data:`MAX_TIR_BYTES`, nothing in it is opened, followed
or run, and every refusal is one :class:`~uturn_ocp.config.errors.ProblemError` naming the
file, the key (``SECTION.KEY``), its line and what is allowed.

What is checked:

- the sections are the known ones (:data:`SECTIONS`), none twice, every key inside one;
- no key twice in a section; a value a finite number or a quoted string (no ``nan``,
  ``inf``, no bare word); the file ends with an end of line (a torn last line is refused as
  truncated);
- ``[UNITS]``: length in metres, force in newtons, angle in radians, mass in kilograms and
  time in seconds are required (converting them would change every stiffness and shape
  factor fitted in them, so other units are refused, naming the key); a pressure in kPa,
  bar or psi is converted to pascals (it enters only NOMPRES, INFLPRES and the pressure
  range);
- ``[MODEL] FITTYP``: 61 (MF 6.1) or 62 (MF 6.2, whose force equations are those of 6.1).
  FITTYP 6 and 21 mark the MF-Tyre 5.2 / PAC2002 equations (MFeval reads both as MF 5.2:
  another camber model, PHY3, PVY3 on gamma, LGAY) and are refused, as is any other;
- in the coefficient sections (:data:`COEFFICIENTS`) every key is an MF 6.1/6.2 coefficient
  and every one the force equations use is present (:data:`REQUIRED`; the pressure terms
  PPX*, PPY* may be absent and are then 0: no pressure effect), and LMUV is 0 (the
  speed-dependent friction of 4.E7 is not modelled);
- FNOMIN, NOMPRES (and INFLPRES if given) positive.
"""
from __future__ import annotations

import difflib
import math
import os
import re
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import Mapping

from .errors import NO_VALUE, ProblemError
from .files import read_bounded

MAX_TIR_BYTES = 1 << 20
"""Largest ``.tir`` read [bytes] (1 MiB; a full MF 6.2 file is about 30 kB)."""

SECTIONS = (
    "MDI_HEADER", "UNITS", "MODEL", "DIMENSION", "OPERATING_CONDITIONS", "INERTIA", "VERTICAL",
    "STRUCTURAL", "CONTACT_PATCH", "INFLATION_PRESSURE_RANGE", "VERTICAL_FORCE_RANGE",
    "LONG_SLIP_RANGE", "SLIP_ANGLE_RANGE", "INCLINATION_ANGLE_RANGE", "SCALING_COEFFICIENTS",
    "LONGITUDINAL_COEFFICIENTS", "OVERTURNING_COEFFICIENTS", "LATERAL_COEFFICIENTS",
    "ROLLING_COEFFICIENTS", "ALIGNING_COEFFICIENTS", "TURNSLIP_COEFFICIENTS", "SHAPE")
"""The sections of an MF 6.1/6.2 property file (SHAPE holds a table of number rows)."""


def _family(spec: str) -> tuple[str, ...]:
    """``"PDY3 PEY5"`` -> PDY1..PDY3, PEY1..PEY5."""
    out = []
    for item in spec.split():
        stem, n = item.rstrip("0123456789"), int(item[len(item.rstrip("0123456789")):])
        out.extend(f"{stem}{i}" for i in range(1, n + 1))
    return tuple(out)


COEFFICIENTS = {
    "LONGITUDINAL_COEFFICIENTS": _family(
        "PCX1 PDX3 PEX4 PKX3 PHX2 PVX2 PPX4 RBX3 RCX1 REX2 RHX1 PTX3"),
    "LATERAL_COEFFICIENTS": _family(
        "PCY1 PDY3 PEY5 PKY7 PHY3 PVY4 PPY5 RBY4 RCY1 REY2 RHY2 RVY6 PTY2"),
    "SCALING_COEFFICIENTS": (
        "LFZO", "LCX", "LMUX", "LEX", "LKX", "LHX", "LVX", "LCY", "LMUY", "LEY", "LKY", "LKYC",
        "LKZC", "LHY", "LVY", "LTR", "LRES", "LXAL", "LYKA", "LVYKA", "LS", "LMX", "LVMX", "LMY",
        "LMP", "LMUV", "LSGKP", "LSGAL", "LGYR"),
}
"""The keys each coefficient section may hold (MF 6.1/6.2; PHY3 and PTX*/PTY* are MF 5.2
names that 6.1 files often keep, at 0, and that the 6.1 force equations do not use)."""

PRESSURE_TERMS = _family("PPX4") + _family("PPY5")
"""The inflation-pressure coefficients: optional, 0 when absent (no pressure effect)."""

REQUIRED = {
    "LONGITUDINAL_COEFFICIENTS": _family("PCX1 PDX3 PEX4 PKX3 PHX2 PVX2 RBX3 RCX1 REX2 RHX1"),
    "LATERAL_COEFFICIENTS": _family("PCY1 PDY3 PEY5 PKY7 PHY2 PVY4 RBY4 RCY1 REY2 RHY2 RVY6"),
    "SCALING_COEFFICIENTS": (
        "LFZO", "LCX", "LMUX", "LEX", "LKX", "LHX", "LVX", "LCY", "LMUY", "LEY", "LKY", "LKYC",
        "LHY", "LVY", "LXAL", "LYKA", "LVYKA"),
}
"""The coefficients the MF 6.1 force equations (models/tyres/mf61.py) use: each must be given."""

FITTYPES = {61: "MF 6.1", 62: "MF 6.2"}
REFUSED_FITTYPES = {6: "MF-Tyre 5.2 / PAC2002", 21: "MF-Tyre 5.2 / PAC2002"}

SI_UNITS = {
    "LENGTH": ("meter", "metre", "meters", "metres", "m"),
    "FORCE": ("newton", "newtons", "n"),
    "ANGLE": ("radian", "radians", "rad"),
    "MASS": ("kg", "kilogram", "kilograms"),
    "TIME": ("second", "seconds", "sec", "s"),
}
PRESSURE_UNITS = {"pascal": 1.0, "pa": 1.0, "n/m2": 1.0, "n/m^2": 1.0, "n/m**2": 1.0,
                  "kpa": 1e3, "kilopascal": 1e3, "bar": 1e5, "psi": 6894.757293168}
"""Pressure units read, with their factor to pascals."""
PRESSURE_KEYS = ("NOMPRES", "INFLPRES", "PRESMIN", "PRESMAX")

_NUMBER = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eEdD][-+]?\d+)?")
_KEY = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")
_SECTION = re.compile(r"\[([A-Za-z0-9_]+)\]")


@dataclass(frozen=True)
class TirFile:
    """A read ``.tir``: each section's values (numbers as floats, SI; strings unquoted) and
    the line of each key."""

    source: str
    fittyp: int
    sections: Mapping[str, Mapping[str, float | str]]
    lines: Mapping[str, int] = field(repr=False)
    """``"SECTION.KEY"`` -> its line (1-based)."""

    @property
    def model(self) -> str:
        return FITTYPES[self.fittyp]

    def value(self, section: str, key: str, default=NO_VALUE):
        got = self.sections.get(section, {}).get(key, default)
        if got is NO_VALUE:
            raise ProblemError(f"{section}.{key}", NO_VALUE, "is missing", self.source)
        return got

    def coefficients(self) -> dict[str, float]:
        """The numbers the MF 6.1 force model reads (``models/tyres/mf61.py``), by their
        ``.tir`` names: the three coefficient sections, FNOMIN, NOMPRES, INFLPRES (NOMPRES
        when not given), the carcass stiffnesses where given, the pressure terms (0 when
        absent)."""
        out = {k: 0.0 for k in PRESSURE_TERMS}
        for section in COEFFICIENTS:
            out.update({k: v for k, v in self.sections.get(section, {}).items()})
        out["FNOMIN"] = self.value("VERTICAL", "FNOMIN")
        out["NOMPRES"] = self.value("OPERATING_CONDITIONS", "NOMPRES")
        out["INFLPRES"] = self.value("OPERATING_CONDITIONS", "INFLPRES", out["NOMPRES"])
        for key in ("LONGITUDINAL_STIFFNESS", "LATERAL_STIFFNESS", "PCFX1", "PCFX2", "PCFX3",
                    "PCFY1", "PCFY2", "PCFY3"):
            if key in self.sections.get("STRUCTURAL", {}):
                out[key] = self.sections["STRUCTURAL"][key]
        out["UNLOADED_RADIUS"] = self.sections.get("DIMENSION", {}).get("UNLOADED_RADIUS",
                                                                        math.nan)
        return out


def _read_bytes(path: Path) -> bytes:
    """At most MAX_TIR_BYTES of a regular file (``files.read_bounded``; a directory is named
    as one, where the YAML loader says it cannot read it)."""
    if Path(path).is_dir():
        raise ProblemError("", NO_VALUE, "is not a regular file (a directory); only regular "
                           "files are read", str(path))
    return read_bounded(path, MAX_TIR_BYTES, "a tyre property file")


def _strip_comment(text: str) -> str:
    """``text`` up to its first ``$`` or ``!`` outside quotes."""
    quote = None
    for i, ch in enumerate(text):
        if quote:
            quote = None if ch == quote else quote
        elif ch in "'\"":
            quote = ch
        elif ch in "$!":
            return text[:i]
    return text


def _value(raw: str, where: str, source: str) -> float | str:
    """A quoted string (unquoted) or a finite number."""
    if len(raw) >= 2 and raw[0] == raw[-1] and raw[0] in "'\"":
        return raw[1:-1]
    if _NUMBER.fullmatch(raw):
        number = float(raw.replace("d", "e").replace("D", "e"))
        if not math.isfinite(number):
            raise ProblemError(where, raw, "must be a finite number", source)
        return number
    if raw.lower().lstrip("+-") in ("nan", "inf", "infinity"):
        raise ProblemError(where, raw, "must be a finite number", source)
    if not raw:
        raise ProblemError(where, NO_VALUE, "has no value (a number or a quoted string)",
                           source)
    raise ProblemError(where, raw, "must be a number or a quoted string", source)


def parse_tir(text: str, source: str = "<tir>") -> TirFile:
    """The :class:`TirFile` in ``.tir`` text; any refusal is a one-line ProblemError."""
    if text and not text.endswith(("\n", "\r")):
        n = text.count("\n") + 1
        raise ProblemError(f"line {n}", NO_VALUE, "the file ends inside a line (truncated?); "
                           "a .tir ends with an end of line", source)
    sections: dict[str, dict[str, float | str]] = {}
    lines: dict[str, int] = {}
    current = None
    for n, line in enumerate(text.splitlines(), start=1):
        body = _strip_comment(line).strip()
        if not body:
            continue
        header = _SECTION.fullmatch(body)
        if header:
            current = header.group(1).upper()
            if current not in SECTIONS:
                near = difflib.get_close_matches(current, SECTIONS, 1)
                hint = f" (did you mean [{near[0]}]?)" if near else ""
                raise ProblemError(f"line {n}", f"[{current}]", "is not a section of an MF "
                                   f"6.1/6.2 property file{hint}", source)
            if current in sections:
                raise ProblemError(f"line {n}", f"[{current}]", "appears twice (first at line "
                                   f"{lines[current]})", source)
            sections[current], lines[current] = {}, n
            continue
        if current is None:
            raise ProblemError(f"line {n}", body, "comes before the first [SECTION]", source)
        if current == "SHAPE":  # a header '{radial width}' and rows of two numbers
            if not (body.startswith("{") and body.endswith("}")):
                for cell in body.split():
                    _value(cell, f"SHAPE (line {n})", source)
            continue
        key, sep, raw = body.partition("=")
        key = key.strip()
        if not sep or not _KEY.fullmatch(key):
            raise ProblemError(f"line {n}", body, "must look like KEY = VALUE", source)
        key = key.upper()
        where = f"{current}.{key} (line {n})"
        if key in sections[current]:
            raise ProblemError(where, raw.strip(), "appears twice in the section (first at "
                               f"line {lines[f'{current}.{key}']})", source)
        allowed = COEFFICIENTS.get(current)
        if allowed is not None and key not in allowed:
            near = difflib.get_close_matches(key, allowed, 1)
            hint = f" (did you mean {near[0]}?)" if near else ""
            raise ProblemError(where, raw.strip(), f"is not an MF 6.1/6.2 coefficient of "
                               f"[{current}]{hint}", source)
        value = _value(raw.strip(), where, source)
        if allowed is not None and not isinstance(value, float):
            raise ProblemError(where, value, "must be a number", source)
        sections[current][key], lines[f"{current}.{key}"] = value, n
    return _checked(sections, lines, source, len(text.splitlines()))


def _checked(sections, lines, source: str, last: int) -> TirFile:
    def where(section, key):
        line = lines.get(f"{section}.{key}")
        return f"{section}.{key}" + (f" (line {line})" if line else "")

    def end_of(section):
        return f" (the section starts at line {lines[section]})" if section in lines else \
            f" (there is no [{section}] section; the file has {last} lines)"

    units = sections.get("UNITS")
    if units is None:
        raise ProblemError("UNITS", NO_VALUE, "is missing: a .tir must say its units (the "
                           "reader does not guess them)", source)
    for key, names in SI_UNITS.items():
        unit = units.get(key)
        if unit is None:
            raise ProblemError(f"UNITS.{key}", NO_VALUE, f"is missing{end_of('UNITS')}", source)
        if str(unit).strip().lower() not in names:
            raise ProblemError(where("UNITS", key), unit, f"must be {names[0]!r}: only SI "
                               "units are read (a non-SI length, force or angle would change "
                               "every coefficient fitted in it)", source)
    factor = PRESSURE_UNITS.get(str(units.get("PRESSURE", "pascal")).strip().lower())
    if factor is None:
        raise ProblemError(where("UNITS", "PRESSURE"), units["PRESSURE"], "must be one of "
                           f"{', '.join(PRESSURE_UNITS)} (converted to pascal)", source)
    for section in sections.values():
        for key in PRESSURE_KEYS:
            if isinstance(section.get(key), float):
                section[key] *= factor

    fittyp = sections.get("MODEL", {}).get("FITTYP", NO_VALUE)
    if fittyp is NO_VALUE:
        raise ProblemError("MODEL.FITTYP", NO_VALUE, f"is missing{end_of('MODEL')}: it says "
                           "which Magic Formula the file holds (61 or 62)", source)
    if not (isinstance(fittyp, float) and fittyp.is_integer() and int(fittyp) in FITTYPES):
        known = REFUSED_FITTYPES.get(int(fittyp)) if isinstance(fittyp, float) \
            and fittyp.is_integer() else None
        what = f" ({known}: its equations are not implemented)" if known else ""
        shown = int(fittyp) if isinstance(fittyp, float) and fittyp.is_integer() else fittyp
        raise ProblemError(where("MODEL", "FITTYP"), shown, "must be 61 (MF 6.1) or 62 (MF "
                           f"6.2){what}", source)

    for section, keys in REQUIRED.items():
        for key in keys:
            if key not in sections.get(section, {}):
                raise ProblemError(f"{section}.{key}", NO_VALUE, f"is missing{end_of(section)}:"
                                   " the MF 6.1 force equations need it", source)
    lmuv = sections["SCALING_COEFFICIENTS"].get("LMUV", 0.0)
    if lmuv != 0.0:
        raise ProblemError(where("SCALING_COEFFICIENTS", "LMUV"), lmuv, "must be 0: the "
                           "speed dependence of friction (4.E7) is not modelled", source)
    for section, key in (("VERTICAL", "FNOMIN"), ("OPERATING_CONDITIONS", "NOMPRES"),
                         ("OPERATING_CONDITIONS", "INFLPRES")):
        value = sections.get(section, {}).get(key, NO_VALUE)
        if value is NO_VALUE and key != "INFLPRES":
            raise ProblemError(f"{section}.{key}", NO_VALUE, f"is missing{end_of(section)}",
                               source)
        if value is not NO_VALUE and not (isinstance(value, float) and value > 0):
            raise ProblemError(where(section, key), value, "must be a number > 0", source)
    return TirFile(source, int(fittyp), sections, lines)


def cached_tir(path: str | Path) -> TirFile:
    """:func:`read_tir`, read once per version of the file (its resolved path, size and
    modification time): a problem's parameters, its checks and a sweep's points ask for it
    again and again. A file that cannot be read is refused by :func:`read_tir` each time."""
    try:
        info = os.stat(path)
    except OSError:
        return read_tir(path)
    return _cached(str(Path(path).resolve()), info.st_size, info.st_mtime_ns)


@lru_cache(maxsize=16)
def _cached(path: str, size: int, mtime_ns: int) -> TirFile:
    return read_tir(path)


def read_tir(path: str | Path) -> TirFile:
    """Read and check a ``.tir`` file (see the module docstring); a ProblemError otherwise."""
    path = Path(path)
    data = _read_bytes(path)
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError:
        try:
            text = data.decode("latin-1")  # TNO files are often Windows-1252/latin-1 text
        except UnicodeDecodeError:  # pragma: no cover - latin-1 decodes any byte
            raise ProblemError("", NO_VALUE, "cannot read the file (not text)", str(path)) from None
    if "\x00" in text:
        raise ProblemError("", NO_VALUE, "cannot read the file (it holds NUL bytes: not a "
                           "text file)", str(path))
    return parse_tir(text, str(path))
