"""The results manifest: what ``make reproduce`` compares, under which names (``configs/paper/reproduce.yaml``).

The Makefile takes its lists from it (``$(OUT)/manifest.mk``, written by ``python -m
orthosis_cli.report.manifest LIST``) and copies it into the results folder as ``manifest.yaml``; the report
reads that copy (or the shipped file when a results folder has none), both the lists and the file names
of each compared controller's results (``files``), which are the Makefile's targets
(``tests/test_reproduce_makefile.py`` keeps the two equal).  So a controller added to the comparison is
added in one place, and a result the report reads is one the Makefile makes.
"""

from __future__ import annotations

import string
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from orthosis_cli import resources
from orthosis_cli.config import from_mapping, read_yaml, require

#: the shipped manifest
SHIPPED = "paper:reproduce"
#: its name in a results folder
NAME = "manifest.yaml"
KIND = "orthosis/reproduce-manifest"


@dataclass(frozen=True)
class Compared:
    """One compared controller: ``NAME.yaml`` in the results folder, its structure and its label."""

    name: str
    structure: str
    label: str


@dataclass(frozen=True)
class Variant:
    """One future-work variant; ``shipped``: its controller is ``configs/paper/NAME.yaml``."""

    name: str
    label: str
    shipped: bool = False


@dataclass(frozen=True)
class Hypothesis:
    """One hypothesis of the ZMP claim: what it changes and the viability ``--set`` options that do it."""

    name: str
    what: str
    sets: tuple[str, ...] = ()


#: the fields of each ``files`` pattern: a compared controller's results have its name, a variant's also
#: the plant, a ZMP hypothesis's map the hypothesis and the paper controller
PLACEHOLDERS = {
    "grid": ("name",),
    "held": ("name",),
    "sim": ("name",),
    "analyze": ("name",),
    "robustness": ("name",),
    "savable_grid": ("name",),
    "variant_sim": ("plant", "name"),
    "variant_grid": ("plant", "name"),
    "variant_robustness": ("plant", "name"),
    "variant_analyze": ("plant", "name"),
    "variant_rig": ("name",),
    "zmp_map": ("hypothesis", "controller"),
}


@dataclass(frozen=True)
class Files:
    """The results of each compared controller, variant and hypothesis: file stems (``.h5``, ``.json``, ``.png``).

    Each is a pattern with ``{name}`` (and ``{plant}``, ``{hypothesis}``, ``{controller}``, see
    ``PLACEHOLDERS``) for :meth:`Manifest.path`.
    """

    grid: str
    held: str
    sim: str
    analyze: str
    robustness: str
    savable_grid: str
    variant_sim: str
    variant_grid: str
    variant_robustness: str
    variant_analyze: str
    variant_rig: str
    zmp_map: str

    def __post_init__(self) -> None:
        for role, fields in PLACEHOLDERS.items():
            pattern = getattr(self, role)
            found = sorted(f for _, f, _, _ in string.Formatter().parse(pattern) if f is not None)
            require(
                found == sorted(fields) and "/" not in pattern and "." not in pattern,
                role,
                f"expected a file stem with {', '.join('{' + f + '}' for f in fields)} and no suffix, got {pattern!r}",
            )


@dataclass(frozen=True)
class Manifest:
    """Body of ``configs/paper/reproduce.yaml``."""

    files: Files
    kind: str = KIND
    compared: tuple[Compared, ...] = ()
    variants: tuple[Variant, ...] = ()
    zmp_hypotheses: tuple[Hypothesis, ...] = ()

    def __post_init__(self) -> None:
        require(self.kind == KIND, "kind", f"expected {KIND}, got {self.kind!r}")
        for key, items in (
            ("compared", self.compared),
            ("variants", self.variants),
            ("zmp_hypotheses", self.zmp_hypotheses),
        ):
            names = [i.name for i in items]
            require(len(set(names)) == len(names), key, f"names must be unique, got {names}")
            for n in names:
                require(n.replace("_", "").isalnum(), key, f"a name is a word of letters, digits and _, got {n!r}")

    def by_structure(self) -> dict[str, list[tuple[str, str]]]:
        """``(name, label)`` of the compared controllers by structure, in the manifest's order."""
        out: dict[str, list[tuple[str, str]]] = {}
        for c in self.compared:
            out.setdefault(c.structure, []).append((c.name, c.label))
        return out

    def compared_rows(self) -> list[tuple[str, str]]:
        """``(name, label)`` of every compared controller."""
        return [(c.name, c.label) for c in self.compared]

    def variant_rows(self) -> list[tuple[str, str]]:
        """``(name, label)`` of every variant."""
        return [(v.name, v.label) for v in self.variants]

    def hypotheses(self) -> dict[str, Hypothesis]:
        """The ZMP hypotheses by name."""
        return {h.name: h for h in self.zmp_hypotheses}

    def path(self, out: Path, role: str, suffix: str = ".h5", **fields: str) -> Path:
        """The result ``role`` (a field of :class:`Files`) in the results folder ``out``.

        Parameters
        ----------
        out : Path
            The results folder.
        role : str
            ``grid``, ``sim``, ``robustness``, ... (``PLACEHOLDERS``).
        suffix : str
            ``.h5``, ``.json`` or ``.png``.
        **fields : str
            The pattern's fields: ``name=``, and ``plant=``, ``hypothesis=``, ``controller=`` where it has them.
        """
        return out / (getattr(self.files, role).format(**fields) + suffix)


def load(results: Path | None = None) -> Manifest:
    """The manifest of a results folder (its ``manifest.yaml``), else the shipped one.

    Parameters
    ----------
    results : Path, optional
        The results folder.
    """
    path = results / NAME if results is not None and (results / NAME).is_file() else resources.resolve(SHIPPED)
    return from_mapping(Manifest, read_yaml(path), str(path))


#: what ``python -m orthosis_cli.report.manifest LIST`` prints, one word per item
LISTS = {
    "compared": lambda m, _: [c.name for c in m.compared],
    "variants": lambda m, _: [v.name for v in m.variants],
    "shipped-variants": lambda m, _: [v.name for v in m.variants if v.shipped],
    "zmp": lambda m, _: [h.name for h in m.zmp_hypotheses],
    "zmp-sets": lambda m, arg: [w for s in m.hypotheses()[arg].sets for w in ("--set", s)],
}


def main(argv: Sequence[str] | None = None) -> int:
    """Print one list of the shipped manifest on one line, for the Makefile.

    Parameters
    ----------
    argv : sequence of str, optional
        ``LIST`` (``compared``, ``variants``, ``shipped-variants``, ``zmp``) or ``zmp-sets NAME``.
    """
    args = list(sys.argv[1:] if argv is None else argv)
    if not args or args[0] not in LISTS or (args[0] == "zmp-sets") != (len(args) == 2):
        print(f"usage: python -m orthosis_cli.report.manifest {{{','.join(LISTS)}}} [NAME]", file=sys.stderr)
        return 2
    m = load()
    if args[0] == "zmp-sets" and args[1] not in m.hypotheses():
        print(f"{SHIPPED}: no ZMP hypothesis {args[1]!r}", file=sys.stderr)
        return 2
    print(" ".join(LISTS[args[0]](m, args[1] if len(args) > 1 else "")))
    return 0


if __name__ == "__main__":
    sys.exit(main())
