"""Mutations of the shipped files and the check every fuzzed command must pass.

``make fuzz`` sets ``ORTHOSIS_FUZZ`` to a factor on every reader's example count (1 under ``make test``)
and ``ORTHOSIS_FUZZ_REPORT`` to a JSON file that receives, per reader, the examples tried and how
many ended cleanly.
"""

from __future__ import annotations

import contextlib
import copy
import faulthandler
import json
import os
import signal
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import h5py
import numpy as np
import yaml
from hypothesis import strategies as st

from orthosis_cli import artefacts
from orthosis_cli.config import parse_yaml

ROOT = Path(__file__).resolve().parent.parent
PAPER = ROOT / "configs" / "paper"
FACTOR = int(os.environ.get("ORTHOSIS_FUZZ", "1") or "1")
#: every exit code errors.py documents, besides 0
DOCUMENTED = {2, 3, 4, 5, 6, 7, 8}
#: exit codes whose line must name the file that was mutated (bad config, damaged artefact, a model with no
#: answer, a synthesis that cannot run, bad data); a rig fault (8) is the device's, and names the run's output
NAMES_THE_FILE = {2, 3, 5, 6, 7}  # one of the inputs given to verdict()
#: exit codes after which a command keeps what it finished (run-rig's log of a faulted run)
KEEPS_PARTIAL = {8, 130}
#: the longest error line that still counts as short: a path (~120 characters in a pytest temp folder), the
#: key, and an unknown key's closest match and allowed keys (cut at 160 characters)
MAX_LINE = 400
#: seconds one example may take before it counts as a hang.  A hang does not end; a slow example does: a
#: mutated rig config (5000 boot periods, 1000 substeps) takes 5-6 s on an idle machine, and make fuzz on a
#: loaded one (load 6-8) stopped one such at 15 s.  So the limit is far above any legitimate example
TIMEOUT_S = 90

STATS: dict[str, list[int]] = {}


def examples(n: int) -> int:
    """Examples per reader: ``n`` under make test, ``n * ORTHOSIS_FUZZ`` under make fuzz."""
    return n * FACTOR


def write_report() -> None:
    """Append this run's tallies to ``ORTHOSIS_FUZZ_REPORT`` (when set)."""
    path = os.environ.get("ORTHOSIS_FUZZ_REPORT")
    if not path or not STATS:
        return
    import fcntl

    p = Path(path)
    # pytest-xdist's workers each add their own tallies: one at a time, through a lock file
    with open(p.with_name(p.name + ".lock"), "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        old = json.loads(p.read_text()) if p.exists() else {}
        for k, (tried, clean) in STATS.items():
            t0, c0 = old.get(k, {}).get("tried", 0), old.get(k, {}).get("clean", 0)
            old[k] = {"tried": t0 + tried, "clean": c0 + clean}
        p.write_text(json.dumps(old, indent=2, sort_keys=True))
    STATS.clear()  # a module's teardown reports its own examples once


#: small limits: a mutation that multiplies a horizon or a grid by 1e3 is still refused or quick
SMALL_LIMITS = {"ORTHOSIS_LIMIT_WORK": "2e7", "ORTHOSIS_LIMIT_STEPS": "2e5", "ORTHOSIS_LIMIT_SAMPLES": "2e5"}


@contextlib.contextmanager
def small_limits() -> Iterator[None]:
    """:data:`SMALL_LIMITS` in the environment for a fuzz module's examples; its tallies reported at the end."""
    old = {k: os.environ.get(k) for k in SMALL_LIMITS}
    os.environ.update(SMALL_LIMITS)
    try:
        yield
    finally:
        for k, v in old.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v
        write_report()


SPECIALS: list[Any] = [
    float("nan"),
    float("inf"),
    float("-inf"),
    1e308,
    -1e308,
    1e-308,
    5e-324,
    -1.0,
    0,
    -1,
    10**30,
    "",
    "1e3",
    "abc",
    [],
    {},
    None,
    True,
    [1.0],
]


def _slots(node: Any, out: list[tuple[Any, Any]]) -> list[tuple[Any, Any]]:
    if isinstance(node, dict):
        for k, v in node.items():
            out.append((node, k))
            _slots(v, out)
    elif isinstance(node, list):
        for i, v in enumerate(node):
            out.append((node, i))
            _slots(v, out)
    return out


def _swap_type(v: Any) -> Any:
    if isinstance(v, bool):
        return "yes please"
    if isinstance(v, (int, float)):
        return [v, v] if v == v else "nan"
    if isinstance(v, str):
        return {"value": v}
    if isinstance(v, list):
        return v[0] if v else 0.5
    if isinstance(v, dict):
        return list(v.values())[:2]
    return 1.5


@st.composite
def mutated_yaml(draw: st.DrawFn, base: dict[str, Any]) -> tuple[str, list[str]]:
    """YAML text of ``base`` after 1-3 mutations: drop, duplicate, swap type, special value, scale."""
    data = copy.deepcopy(base)
    ops: list[str] = []
    dup = False
    for _ in range(draw(st.integers(1, 3))):
        slots = _slots(data, [])
        if not slots:
            break
        parent, key = slots[draw(st.integers(0, len(slots) - 1))]
        op = draw(st.sampled_from(["drop", "duplicate", "swap", "special", "scale"]))
        ops.append(f"{op} {key}")
        if op == "drop":
            if isinstance(parent, dict):
                del parent[key]
            else:
                parent.pop(key)
        elif op == "duplicate":
            dup = True
        elif op == "swap":
            parent[key] = _swap_type(parent[key])
        elif op == "special":
            # a copy: a list or mapping from SPECIALS edited by a later mutation must not change SPECIALS
            # (hypothesis then sees the strategy draw differently on a replay: FlakyStrategyDefinition)
            parent[key] = copy.deepcopy(draw(st.sampled_from(SPECIALS)))
        else:
            v = parent[key]
            if isinstance(v, (int, float)) and not isinstance(v, bool):
                factor = draw(st.sampled_from([1e6, -1.0, 1e-6, 0.0, 1e3]))
                parent[key] = type(v)(v * factor) if isinstance(v, float) else int(v * factor)
    text = yaml.safe_dump(data, sort_keys=False, default_flow_style=None)
    if dup:
        lines = text.splitlines()
        i = draw(st.integers(0, max(0, len(lines) - 1)))
        lines.insert(i, lines[i] if lines else "x: 1")
        text = "\n".join(lines) + "\n"
    return text, ops


def load_base(path: Path, **changes: Any) -> dict[str, Any]:
    """A shipped YAML file as a mapping, with dotted-key ``changes`` (the small-work settings) applied."""
    data = parse_yaml(path.read_text())
    for dotted, value in changes.items():
        node = data
        *parents, last = dotted.split("__")
        for p in parents:
            node = node.setdefault(p, {})
        node[last] = value
    return data


@st.composite
def byte_damage(draw: st.DrawFn, size: int) -> tuple[str, int, int, tuple[int, ...]]:
    """How to damage a file of ``size`` bytes: (op, offset, length, flipped offsets), for :func:`damage`."""
    op = draw(st.sampled_from(["truncate", "flip", "zero", "empty"]))
    offs = tuple(draw(st.lists(st.integers(0, size - 1), min_size=1, max_size=8))) if op == "flip" else ()
    return op, draw(st.integers(0, size - 1)), draw(st.integers(1, 4096)), offs


def damage(raw: bytes, how: tuple[str, int, int, tuple[int, ...]]) -> bytes:
    """``raw`` emptied, truncated at the offset, with bytes flipped, or with a block zeroed."""
    op, start, size, offs = how
    if op == "empty":
        return b""
    if op == "truncate":
        return raw[:start]
    buf = bytearray(raw)
    if op == "flip":
        for o in offs:
            buf[o] ^= 0xA5
        return bytes(buf)
    buf[start : start + size] = bytes(len(buf[start : start + size]))
    return bytes(buf)


@st.composite
def h5_edit(draw: st.DrawFn, names: list[str], attrs: list[str]) -> list[tuple[str, str, Any]]:
    """Edits of an HDF5 artefact's contents: (op, name, value) for :func:`apply_h5_edits`."""
    edits = []
    for _ in range(draw(st.integers(1, 3))):
        op = draw(st.sampled_from(["delete", "nan", "inf", "shorten", "reshape", "attr", "scale", "empty"]))
        if op == "attr":
            edits.append((op, draw(st.sampled_from(attrs)), draw(st.sampled_from(SPECIALS[:14]))))
        else:
            edits.append((op, draw(st.sampled_from(names)), draw(st.sampled_from([1e6, -1.0, 0.0, 1e-9]))))
    return edits


def apply_h5_edits(path: Path, edits: list[tuple[str, str, Any]]) -> None:
    """Apply :func:`h5_edit`'s edits to ``path`` in place, and seal it again.

    The new seal stands for a writer that got the contents wrong (a bug, another version): without it
    every edit would end at the seal check, and the readers' own checks would go untested.
    """
    _edit(path, edits)
    artefacts.seal(path)


def _edit(path: Path, edits: list[tuple[str, str, Any]]) -> None:
    with h5py.File(path, "a") as fh:
        for op, name, value in edits:
            if op == "attr":
                if value is None:
                    if name in fh.attrs:
                        del fh.attrs[name]
                else:
                    try:
                        fh.attrs[name] = np.asarray(value) if isinstance(value, list) else value
                    except (TypeError, OverflowError):  # 10**30 has no HDF5 integer type: store its text
                        fh.attrs[name] = str(value)
                continue
            if name not in fh or not isinstance(fh[name], h5py.Dataset):
                continue
            ds = fh[name]
            data = ds[()]
            if op == "delete":
                del fh[name]
                continue
            if not isinstance(data, np.ndarray) or data.dtype.kind not in "fiub":
                continue
            arr = np.asarray(data, dtype=float)
            if op == "nan" and arr.size:
                arr.flat[arr.size // 2] = np.nan
            elif op == "inf" and arr.size:
                arr.flat[0] = np.inf
            elif op == "shorten":
                arr = arr[: max(0, len(arr) // 3)] if arr.ndim else arr
            elif op == "reshape":
                arr = arr.reshape(-1, 1)[:, [0, 0]] if arr.size else arr
            elif op == "scale":
                arr = arr * value
            elif op == "empty":
                arr = arr[:0] if arr.ndim else arr
            del fh[name]
            fh[name] = arr


class ExampleTimeout(BaseException):
    """An example ran past :data:`TIMEOUT_S` (a BaseException: the CLI's handler must not swallow it)."""


@contextlib.contextmanager
def time_limit(seconds: int = TIMEOUT_S, example: str = "") -> Iterator[None]:
    """Raise :class:`ExampleTimeout` in the main thread after ``seconds``.

    Under ``make fuzz`` the running ``example`` (the command and the mutated file) is written beside the
    report first, with the stacks if it hangs: a hang in compiled code ends the worker, whose own output
    pytest-xdist does not show, and the file is then the only record of what hung.
    """

    def _raise(signum: int, frame: Any) -> None:
        raise ExampleTimeout(f"example took more than {seconds} s")

    report = os.environ.get("ORTHOSIS_FUZZ_REPORT")
    record = Path(report).with_name(f"fuzz_running_{os.getpid()}.txt") if report else None
    sink = None
    if record is not None:
        sink = open(record, "w")  # noqa: SIM115 (closed below, after the dump is cancelled)
        sink.write(example + "\n")
        sink.flush()
    old = signal.signal(signal.SIGALRM, _raise)
    signal.alarm(seconds)
    # a hang inside compiled code never returns to Python for the alarm: dump every stack and end the run
    faulthandler.dump_traceback_later(2 * seconds, exit=True, file=sink if sink is not None else sys.stderr)
    try:
        yield
    finally:
        faulthandler.cancel_dump_traceback_later()
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)
        if sink is not None and record is not None:
            sink.close()
            record.unlink()


def describe(args: list[str], mutated: Path) -> str:
    """The command and the mutated text file, for :func:`time_limit`'s record of the running example."""
    text = mutated.read_text(errors="replace") if mutated.suffix in (".yaml", ".csv") else "(binary)"
    return f"orthosis {' '.join(args)}\n--- {mutated.name}\n{text[:20000]}"


def verdict(res: Any, files: list[Path], out: Path | None) -> str | None:
    """Why the result of a fuzzed command is not clean, or None when it is.

    Clean: exit 0 with a readable output, or a documented exit code with one short ``error:`` line that
    names one of ``files`` (for a bad config, damaged artefact or bad data).
    """
    code = res.exit_code
    if res.exception is not None and not isinstance(res.exception, SystemExit):
        return f"exception {type(res.exception).__name__}: {res.exception}"
    if "Traceback" in res.output:
        return "traceback in the output"
    if code == 0:
        if out is None:
            return None
        if not out.exists():
            return f"exit 0 but no {out}"
        return _unreadable(out, "exit 0 but") if out.suffix == ".h5" else None
    if code not in DOCUMENTED:
        return f"exit {code}: {res.stderr.strip()[-300:]}"
    errors = [ln for ln in res.stderr.strip().splitlines() if ln.startswith("error:")]
    if code == 8 and not errors and "the device faulted" in res.stderr:
        errors = [ln for ln in res.stderr.splitlines() if "the device faulted" in ln]  # run-rig's documented line
    if len(errors) != 1:
        return f"exit {code} with {len(errors)} error lines: {res.stderr.strip()[-300:]}"
    line = errors[0]
    if len(line) > MAX_LINE:
        return f"exit {code}, error line of {len(line)} characters"
    if code in NAMES_THE_FILE and not any(str(f) in line or f.name in line for f in files):
        return f"exit {code} without naming {[f.name for f in files]}: {line}"
    if out is not None and out.exists():
        if code not in KEEPS_PARTIAL:
            return f"exit {code} but {out} was written"
        return _unreadable(out, f"exit {code} kept")
    return None


def _unreadable(out: Path, what: str) -> str | None:
    """Why ``out`` is no artefact (unreadable, or without a kind), after ``what``; None when it is one."""
    try:
        with h5py.File(out, "r") as fh:
            if "kind" not in fh.attrs:
                return f"{what} {out}, which has no kind"
    except OSError as exc:
        return f"{what} {out}, which is unreadable: {exc}"
    return None


def tally(reader: str, problem: str | None) -> None:
    """Count one example of ``reader``, clean or not."""
    tried_clean = STATS.setdefault(reader, [0, 0])
    tried_clean[0] += 1
    tried_clean[1] += problem is None
