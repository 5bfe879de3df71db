"""The README's and docs' result numbers checked against a results folder (``make check-docs``).

A number in a document that a command of ``make reproduce`` produced carries a marker right after it,
an HTML comment (invisible on GitHub) that names where the number comes from::

    chose J = 4.49<!-- result: synth_mbc.json J.J --> (the lowest J ...)
    17.0<!-- result: cmp_paper_mbc_grid.h5 within x100 -->% of the default grid

``result: SOURCE SELECTOR [xSCALE]``:

- ``SOURCE`` a file of the results folder: a ``--json`` summary (``NAME.json``; ``SELECTOR`` is a key
  path, dots between keys, list indices as numbers) or a viability map (``NAME.h5``; ``SELECTOR`` one
  of :data:`MAP_STATS`, shares of all the map's cells from 0 to 1, the peak torque in Nm);
  or ``paper:ID``, the reproduced value of the paper-numbers table's entry ``ID``
  (``configs/paper/paper_numbers.yaml``; ``SELECTOR`` then ``value``);
- ``xSCALE`` multiplies the result (``x100`` for a percentage, ``x1000`` for mm from m).

The number is the one written immediately before the marker.  It agrees when the result, scaled and
rounded to as many decimals as the text shows, is the text.  ``--fix`` writes the result in place with
the same number of decimals.  The numbers the paper prints, config values and inputs carry no marker.

A machine-dependent measurement (a wall time) is not a result that can be reproduced: it carries
``<!-- measured: DATE, WHERE -->`` (a date ``YYYY-MM-DD`` and the machine) instead, and is never checked.

``python -m orthosis_cli.report.docnumbers RESULTS [DOC ...] [--fix]`` (``make check-docs``, and the last step
of ``make reproduce``) lists every marked number that differs from its result as ``file:line``, the text's
value, the result's value and the marker, and exits 1 when there is one (2 for a marker that cannot be read
or names what the results folder does not have).
"""

from __future__ import annotations

import argparse
import json
import math
import re
import sys
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

#: the marker of a result number: ``<!-- result: SOURCE SELECTOR [xSCALE] -->``
MARKER_RE = re.compile(r"<!--\s*(result|measured):(.*?)-->")
#: the number written immediately before a marker (a sign only where it is not a range's or a word's hyphen)
NUMBER_RE = re.compile(r"([-+]?)(\d+(?:\.\d+)?)$")
#: what a ``measured`` marker must say: when
DATE_RE = re.compile(r"\b\d{4}-\d{2}-\d{2}\b")
#: the statistics of a viability map a marker can name (shares of all its cells, the peak torque in Nm)
MAP_STATS = ("viable", "within", "stands_up", "hyperextension", "zmp", "destabilised", "peak_torque", "possible")
#: the documents make check-docs reads, relative to the repository
DEFAULT_DOCS = ("README.md", "docs/*.md")


class MarkerError(ValueError):
    """A marker that cannot be read, or that names a file or key the results folder does not have."""


@dataclass(frozen=True)
class Marker:
    """One marked number of a document.

    ``kind`` is ``result`` (checked) or ``measured`` (a dated measurement, not checked); a measured
    marker has no number, source or selector.
    """

    path: Path
    line: int
    kind: str
    text: str
    start: int
    end: int
    source: str = ""
    selector: str = ""
    scale: float = 1.0
    note: str = ""

    @property
    def where(self) -> str:
        """``file:line``."""
        return f"{self.path}:{self.line}"

    @property
    def key(self) -> str:
        """What the number is: source, selector and scale as the marker writes them."""
        return " ".join([self.source, self.selector] + ([f"x{self.scale:g}"] if self.scale != 1.0 else []))

    @property
    def decimals(self) -> int:
        """The decimals the text shows."""
        return len(self.text.split(".")[1]) if "." in self.text else 0

    @property
    def value(self) -> float:
        """The text's number."""
        return float(self.text)

    def format(self, v: float) -> str:
        """``v`` written as the text writes its number: as many decimals, a ``+`` where it has one.

        Parameters
        ----------
        v : float
            The result, scaled.
        """
        plus = self.text.startswith("+")
        s = f"{v:+.{self.decimals}f}" if plus else f"{v:.{self.decimals}f}"
        if float(s) == 0:  # no "-0.0"
            s = ("+" if plus else "") + s.lstrip("+-")
        return s


@dataclass(frozen=True)
class Finding:
    """A marked number that differs from its result, or a marker that cannot be checked."""

    marker: Marker
    result: float | None
    problem: str = ""

    def line(self) -> str:
        """One line for the list make check-docs prints."""
        m = self.marker
        if self.problem:
            return f"{m.where}: {self.problem} [{m.key}]"
        assert self.result is not None
        said = m.format(self.result)
        return f"{m.where}: the text says {m.text}, the results say {said} [{m.key}] ({self.result:.6g})"


def _code_fences(lines: Sequence[str]) -> list[bool]:
    inside, flags = False, []
    for line in lines:
        if line.lstrip().startswith("```"):
            flags.append(True)
            inside = not inside
        else:
            flags.append(inside)
    return flags


def parse_marker(path: Path, lineno: int, line: str, m: re.Match[str]) -> Marker:
    """The marker ``m`` of ``line`` with the number it follows.

    Parameters
    ----------
    path : Path
        The document.
    lineno : int
        The line's number, from 1.
    line : str
        The line.
    m : re.Match
        The marker's match of :data:`MARKER_RE` in the line.
    """
    where = f"{path}:{lineno}"
    kind, body = m.group(1), m.group(2).strip()
    if kind == "measured":
        if not DATE_RE.search(body) or "," not in body:
            raise MarkerError(f"{where}: a measured marker gives a date (YYYY-MM-DD) and where: {m.group(0)}")
        return Marker(path, lineno, kind, "", m.start(), m.start(), note=body)
    words = body.split()
    n = NUMBER_RE.search(line[: m.start()])
    if n is None:
        raise MarkerError(f"{where}: no number immediately before the marker {m.group(0)}")
    sign, digits = n.group(1), n.group(2)
    start = n.start(2)
    before = line[: n.start()]
    if sign and not (before and (before[-1].isalnum() or before[-1] in "._")):
        start = n.start()
    else:
        sign = ""
    if before.endswith(".") and before[:-1][-1:].isdigit():  # the decimals of a longer number (1.2.3)
        raise MarkerError(f"{where}: the number before the marker {m.group(0)} is not a plain decimal")
    if len(words) not in (2, 3):
        raise MarkerError(f"{where}: expected result: SOURCE SELECTOR [xSCALE], got {m.group(0)}")
    source, selector = words[0], words[1]
    scale = 1.0
    if len(words) == 3:
        try:
            if not words[2].startswith("x"):
                raise ValueError(words[2])
            scale = float(words[2][1:])
        except ValueError:
            raise MarkerError(f"{where}: the scale is xNUMBER (x100, x1000), got {words[2]!r}") from None
    if not (re.fullmatch(r"[\w.-]+\.(json|h5)", source) or source.startswith("paper:")):
        raise MarkerError(f"{where}: the source is NAME.json, NAME.h5 or paper:ID, got {source!r}")
    if source.endswith(".h5") and selector not in MAP_STATS:
        raise MarkerError(f"{where}: a map's statistic is one of {', '.join(MAP_STATS)}, got {selector!r}")
    if source.startswith("paper:") and selector != "value":
        raise MarkerError(f"{where}: a paper-numbers entry's selector is 'value', got {selector!r}")
    return Marker(path, lineno, kind, sign + digits, start, n.end(), source, selector, scale)


def markers(path: Path) -> list[Marker]:
    """Every marker of a Markdown document, in order.

    Parameters
    ----------
    path : Path
        The document.  A marker inside a fenced code block would show as text: it is an error.
    """
    lines = path.read_text(encoding="utf-8").splitlines()
    out = []
    for i, (line, in_code) in enumerate(zip(lines, _code_fences(lines), strict=True), start=1):
        for m in MARKER_RE.finditer(line):
            if in_code:
                raise MarkerError(f"{path}:{i}: a marker inside a code block shows as text: {m.group(0)}")
            out.append(parse_marker(path, i, line, m))
    return out


def resolve_docs(docs: Iterable[str | Path], root: Path = Path(".")) -> list[Path]:
    """The documents named (glob patterns allowed, relative to ``root``), sorted, each once.

    Parameters
    ----------
    docs : iterable of str or Path
        Paths or patterns (``docs/*.md``).
    root : Path
        Where relative names start.
    """
    found: list[Path] = []
    for d in docs:
        s = str(d)
        hits = sorted(root.glob(s)) if any(c in s for c in "*?[") else [root / s]
        found += [h for h in hits if h not in found]
    return found


class Results:
    """A results folder, each file read once."""

    def __init__(self, folder: Path) -> None:
        self.folder = folder
        self._cache: dict[str, Any] = {}

    def _file(self, name: str) -> Path:
        f = self.folder / name
        if not f.is_file():
            raise MarkerError(f"{name}: not in {self.folder} (make reproduce writes it; did that step run?)")
        return f

    def json(self, name: str) -> Any:
        """A ``--json`` summary.

        Parameters
        ----------
        name : str
            Its file name.
        """
        if name not in self._cache:
            self._cache[name] = json.loads(self._file(name).read_text(encoding="utf-8"))
        return self._cache[name]

    def map_stat(self, name: str, stat: str) -> float:
        """A statistic of a viability map (:data:`MAP_STATS`).

        Parameters
        ----------
        name : str
            The map's file name.
        stat : str
            ``viable``, ``within`` (viable, every peak torque within 17.2 Nm), ``stands_up`` (that, and
            settled), ``hyperextension``, ``zmp`` (each alone or both), ``destabilised``: shares of all the
            map's cells; ``peak_torque``: the largest over the balanced cells, Nm; ``possible``: the share
            of ``savable.h5``'s savable starts that the map stands up (the fraction of the possible).
        """
        import numpy as np

        from orthosis_cli.errors import ArtefactError
        from orthosis_cli.report.common import map_fractions, possible, stood_up
        from orthosis_cli.sim.verdict import Outcome
        from orthosis_cli.sim.viability_store import read_map

        f = self._file(name)
        if stat == "within":
            fr = map_fractions(f)
            assert fr is not None
            return fr["within"]
        if stat == "stands_up":
            return float(stood_up(f).mean())
        if stat == "possible":
            try:
                return float(possible(f, self._file("savable.h5"))["possible"])
            except ArtefactError as exc:
                raise MarkerError(f"{name}: {exc}") from None
        m = read_map(f)
        o = m.outcome
        if stat == "peak_torque":
            sel = np.isfinite(m.maps["peak_torque_nm"]) & (o >= 0) & (o != Outcome.NO_BALANCED_IC)
            return float(np.max(m.maps["peak_torque_nm"][sel]))
        share = {
            "viable": o == Outcome.VIABLE,
            "hyperextension": (o == Outcome.KNEE_HYPEREXTENSION) | (o == Outcome.BOTH),
            "zmp": (o == Outcome.ZMP_EXIT) | (o == Outcome.BOTH),
            "destabilised": o == Outcome.DESTABILISED,
        }[stat]
        return float(share.mean())

    def paper_number(self, ident: str) -> float:
        """The reproduced value of one entry of the paper-numbers table.

        Parameters
        ----------
        ident : str
            The entry's id (``eq16.P11.k_h1``).
        """
        from orthosis_cli.report import paper_numbers as pn

        table = self._cache.get("paper:") or pn.load_table()
        self._cache["paper:"] = table
        hits = [(g, n) for g in table.groups for n in g.numbers if n.id == ident]
        if not hits:
            raise MarkerError(f"paper:{ident}: no such entry in configs/paper/paper_numbers.yaml")
        g, n = hits[0]
        one = pn.PaperNumbers([pn.NumberGroup(g.source, g.title, g.how, [n], g.tol, g.rtol, g.reason)])
        (row,) = pn.reproduce(self.folder, one)
        if row.reproduced is None:
            raise MarkerError(f"paper:{ident}: {row.missing}")
        return row.reproduced

    def value(self, mk: Marker) -> float:
        """The result a marker names, scaled.

        Parameters
        ----------
        mk : Marker
            A ``result`` marker.
        """
        if mk.source.startswith("paper:"):
            v: Any = self.paper_number(mk.source.removeprefix("paper:"))
        elif mk.source.endswith(".h5"):
            v = self.map_stat(mk.source, mk.selector)
        else:
            v = self.json(mk.source)
            for k in mk.selector.split("."):
                try:
                    v = v[int(k)] if isinstance(v, list) else v[k]
                except (KeyError, IndexError, ValueError, TypeError):
                    raise MarkerError(f"{mk.source}: no key {mk.selector!r} (at {k!r})") from None
        if isinstance(v, bool) or not isinstance(v, int | float):
            raise MarkerError(f"{mk.source} {mk.selector}: not a number ({json.dumps(v)[:60]})")
        if not math.isfinite(v):
            raise MarkerError(f"{mk.source} {mk.selector}: not finite ({v})")
        return float(v) * mk.scale


def check(results: Path, docs: Iterable[Path]) -> tuple[list[Marker], list[Finding]]:
    """Every marker of ``docs`` and the marked numbers that differ from ``results`` (or cannot be checked).

    Parameters
    ----------
    results : Path
        The results folder (what ``make reproduce`` wrote).
    docs : iterable of Path
        The documents.
    """
    res = Results(results)
    found: list[Marker] = []
    findings: list[Finding] = []
    for doc in docs:
        try:
            marks = markers(doc)
        except MarkerError as exc:
            findings.append(Finding(Marker(doc, 0, "result", "", 0, 0), None, str(exc)))
            continue
        found += marks
        for mk in marks:
            if mk.kind != "result":
                continue
            try:
                v = res.value(mk)
            except MarkerError as exc:
                findings.append(Finding(mk, None, str(exc)))
                continue
            if mk.format(v) != mk.format(mk.value):
                findings.append(Finding(mk, v))
    return found, findings


def disagreements(marks: Iterable[Marker]) -> list[list[Marker]]:
    """Groups of markers that name one result but quote different numbers (at the coarser of their precisions).

    Parameters
    ----------
    marks : iterable of Marker
        The markers of the documents (:func:`markers`).
    """
    by_key: dict[str, list[Marker]] = {}
    for mk in marks:
        if mk.kind == "result":
            by_key.setdefault(mk.key, []).append(mk)
    out = []
    for group in by_key.values():
        coarse = min(group, key=lambda mk: mk.decimals)
        if len({coarse.format(mk.value) for mk in group}) > 1:
            out.append(group)
    return out


def fix(results: Path, docs: Iterable[Path]) -> list[Finding]:
    """Write each marked number's result in place (same decimals); what was changed or could not be.

    Parameters
    ----------
    results : Path
        The results folder.
    docs : iterable of Path
        The documents, rewritten where a number differs.
    """
    done = []
    for doc in docs:
        _, findings = check(results, [doc])
        stale = [f for f in findings if not f.problem and f.result is not None]
        done += [f for f in findings if f.problem]
        if not stale:
            continue
        lines = doc.read_text(encoding="utf-8").split("\n")
        for f in sorted(stale, key=lambda f: (f.marker.line, -f.marker.start)):
            mk = f.marker
            assert f.result is not None
            row = lines[mk.line - 1]
            lines[mk.line - 1] = row[: mk.start] + mk.format(f.result) + row[mk.end :]
        doc.write_text("\n".join(lines), encoding="utf-8")
        done += stale
    return done


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m orthosis_cli.report.docnumbers RESULTS [DOC ...] [--fix]``.

    Parameters
    ----------
    argv : sequence of str, optional
        The arguments (default: ``sys.argv[1:]``).
    """
    p = argparse.ArgumentParser(
        prog="python -m orthosis_cli.report.docnumbers",
        description="Check the README's and docs' marked result numbers against a results folder.",
    )
    p.add_argument("results", type=Path, help="the results folder (make reproduce's OUT)")
    p.add_argument("docs", nargs="*", default=list(DEFAULT_DOCS), help="documents or patterns (README.md docs/*.md)")
    p.add_argument("--fix", action="store_true", help="write each stale number's result in place")
    a = p.parse_args(list(sys.argv[1:] if argv is None else argv))
    docs = resolve_docs(a.docs)
    missing = [d for d in docs if not d.is_file()]
    if missing or not a.results.is_dir():
        for d in [*missing, *([] if a.results.is_dir() else [a.results])]:
            print(f"check-docs: {d}: not found", file=sys.stderr)
        return 2
    if a.fix:
        changed = fix(a.results, docs)
        for f in changed:
            print(("cannot fix: " if f.problem else "fixed: ") + f.line())
        return 2 if any(f.problem for f in changed) else 0
    found, findings = check(a.results, docs)
    n = sum(mk.kind == "result" for mk in found)
    measured = sum(mk.kind == "measured" for mk in found)
    split = disagreements(found)
    for f in findings:
        print(f.line())
    for g in split:
        quoted = "; ".join(f"{mk.where} {mk.text}" for mk in g)
        print(f"the same result quoted differently: {quoted} [{g[0].key}]")
    stale = sum(not f.problem for f in findings)
    broken = len(findings) - stale
    print(
        f"check-docs: {n} marked numbers in {len(docs)} documents against {a.results}: {n - len(findings)} agree, "
        f"{stale} stale, {broken} cannot be checked; {measured} dated measurements not checked"
        + ("; --fix writes the results into the documents" if stale else ""),
        file=sys.stderr,
    )
    if broken:
        return 2
    return 1 if stale or split else 0


if __name__ == "__main__":
    sys.exit(main())
