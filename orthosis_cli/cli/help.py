"""How ``--help`` shows options: plain metavars (``PATH``, ``N``, ``KEY=VALUE``) and flags without one.

typer 0.29 writes every option's Python type as its placeholder (``<bool>`` beside each flag,
``<list[str]>`` beside ``--set``).  The command and group classes here give each option without
an explicit ``metavar`` the conventional one of its type before the help is drawn, so no command
module has to spell it out.
"""

from __future__ import annotations

from typing import Any

from typer.core import TyperCommand, TyperGroup, TyperOption

#: typer's placeholder of a type -> the conventional metavar
_METAVARS = {
    "<path>": "PATH",
    "<int>": "N",
    "<int range>": "N",
    "<float range>": "X",
    "<float>": "X",
    "<str>": "TEXT",
    "<list[str]>": "TEXT",
    "<list[path]>": "PATH",
    "<list[float]>": "X",
    "<list[int]>": "N",
}
#: the options whose values are ``dotted.key=value`` overrides
_OVERRIDES = ("--set", "--model-set")


def conventional_metavars(params: list[Any], ctx: Any) -> list[Any]:
    """Give each option without an explicit ``metavar`` the conventional one; a flag gets none.

    Parameters
    ----------
    params : list
        The command's parameters (typer's options and arguments).
    ctx : click.Context
        The context the help is drawn in.
    """
    for p in params:
        if not isinstance(p, TyperOption) or p.metavar is not None:
            continue  # an argument keeps its name in the usage line
        if p.is_flag and not p.count:
            p.metavar = ""
        elif any(o in _OVERRIDES for o in p.opts):
            p.metavar = "KEY=VALUE"
        else:
            shown = p.display_type(ctx)
            if shown in _METAVARS:
                p.metavar = _METAVARS[shown]
    return params


class OrthosisCommand(TyperCommand):
    """A command whose help shows conventional metavars (see the module docstring)."""

    def get_params(self, ctx: Any) -> list[Any]:
        """The parameters, their metavars set for the help.

        Parameters
        ----------
        ctx : click.Context
            The command's context.
        """
        return conventional_metavars(super().get_params(ctx), ctx)


class OrthosisGroup(TyperGroup):
    """The ``orthosis`` group, with the same help conventions for its own options."""

    def get_params(self, ctx: Any) -> list[Any]:
        """The parameters, their metavars set for the help.

        Parameters
        ----------
        ctx : click.Context
            The group's context.
        """
        return conventional_metavars(super().get_params(ctx), ctx)
