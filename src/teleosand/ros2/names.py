"""ROS 2 names and parameters on the command line (``--ros-args``), read as ``rcl`` reads them.

A node's topic names are resolved as ``rcl`` resolves them: an absolute name (``/joy``) stays
as it is, a relative one (``joy``) goes under the node's namespace (``/cell1/joy``), a private
one (``~/status``) under the node's own name (``/cell1/teleosand_controller/status``). A
remapping ``-r from:=to`` replaces a name whose resolved form is ``from``'s (both sides are
resolved the same way); ``-r __ns:=/cell1`` sets the namespace and ``-r __node:=sander`` the
node's name. ``-p name:=value`` sets a parameter: dots nest (``limits.max_force:=40N`` is
``~limits/max_force`` of the ROS 1 node), and the value is read as YAML reads a scalar or a
flow list (``500Hz`` a string, ``2`` an integer, ``true`` a flag, ``[1.0, 0.0]`` a list).

On DDS, the ROS 2 topic ``/cell1/joy`` is the topic ``rt/cell1/joy`` (:func:`dds_topic`).

Examples
--------
>>> args = RosArgs.parse(["--ros-args", "-r", "__ns:=/cell1", "-r", "joy:=/gamepad",
...                       "-p", "rate:=500Hz", "-p", "limits.max_force:=40N"])
>>> names = args.names("teleosand_controller")
>>> names.resolve("joy"), names.resolve("force_setpoint"), names.resolve("~/status")
('/gamepad', '/cell1/force_setpoint', '/cell1/teleosand_controller/status')
>>> args.params
{'rate': '500Hz', 'limits': {'max_force': '40N'}}
>>> dds_topic("/cell1/force_setpoint")
'rt/cell1/force_setpoint'
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

from ..errors import InvalidParameterError

__all__ = ["NodeNames", "RosArgs", "dds_topic", "parse_value"]

_TOKEN = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")


def dds_topic(name: str) -> str:
    """The DDS topic of a resolved ROS 2 topic name (``/a/b`` -> ``rt/a/b``)."""
    return "rt" + name


def parse_value(text: str) -> Any:
    """A parameter value as ROS 2 reads ``-p name:=value`` (a YAML scalar or flow list).

    Examples
    --------
    >>> [parse_value(v) for v in ("2", "-0.5", "true", "False", "500Hz", "[1.0, 0.0]", "''")]
    [2, -0.5, True, False, '500Hz', [1.0, 0.0], '']
    """
    s = text.strip()
    low = s.lower()
    if low in ("true", "false", "yes", "no", "on", "off"):
        return low in ("true", "yes", "on")
    if s.startswith("[") and s.endswith("]"):
        items = [i for i in (x.strip() for x in s[1:-1].split(",")) if i]
        return [parse_value(i) for i in items]
    if len(s) >= 2 and s[0] == s[-1] and s[0] in "'\"":
        return s[1:-1]
    for kind in (int, float):
        try:
            return kind(s)
        except ValueError:
            pass
    return s


def _private(name: str) -> str:
    """ROS 1's private ``~name`` (the shared settings' spelling) as ROS 2's ``~/name``."""
    if name.startswith("~") and not name.startswith("~/") and name != "~":
        return "~/" + name[1:]
    return name


def _check_name(name: str, what: str) -> None:
    name = _private(name)
    body = name[2:] if name.startswith("~/") else name.lstrip("/")
    if name in ("~", "/"):
        return
    if not body or not all(_TOKEN.fullmatch(t) for t in body.split("/")):
        raise InvalidParameterError(
            what,
            name,
            "a ROS 2 name: tokens of letters, digits and _ (not starting with a digit) "
            "separated by /, optionally starting with / or ~/",
        )


@dataclass(frozen=True, slots=True)
class NodeNames:
    """A node's name, namespace and remappings: resolves its topic names.

    Parameters
    ----------
    node : str
        The node's name (no slashes).
    namespace : str
        Absolute namespace, ``/`` for the root.
    remaps : tuple of (str, str)
        ``(from, to)`` rules, in the order given; the first that matches wins.
    """

    node: str
    namespace: str = "/"
    remaps: tuple[tuple[str, str], ...] = ()

    def __post_init__(self) -> None:
        if "/" in self.node or not _TOKEN.fullmatch(self.node):
            raise InvalidParameterError("__node", self.node, "a node name without slashes")
        ns = self.namespace if self.namespace.startswith("/") else "/" + self.namespace
        ns = ns.rstrip("/") or "/"
        _check_name(ns, "__ns")
        object.__setattr__(self, "namespace", ns)

    def expand(self, name: str) -> str:
        """``name`` made absolute under the namespace and node name (no remapping).

        ``~name`` is read as ``~/name``, as ROS 1 spells a private name.
        """
        name = _private(name)
        _check_name(name, "topic name")
        base = "" if self.namespace == "/" else self.namespace
        if name.startswith("/"):
            return name
        if name == "~":
            return f"{base}/{self.node}"
        if name.startswith("~/"):
            return f"{base}/{self.node}/{name[2:]}"
        return f"{base}/{name}"

    def resolve(self, name: str) -> str:
        """The absolute ROS 2 name of ``name`` after the remappings."""
        full = self.expand(name)
        for source, target in self.remaps:
            if self.expand(source) == full:
                return self.expand(target)
        return full

    @property
    def fully_qualified(self) -> str:
        """``/namespace/node``."""
        return self.expand("~")


@dataclass(frozen=True, slots=True)
class RosArgs:
    """What ``--ros-args`` said: remappings and parameters.

    Attributes
    ----------
    remaps : tuple of (str, str)
        Topic remappings, without ``__ns`` and ``__node``.
    namespace : str or None
        From ``-r __ns:=...``.
    node : str or None
        From ``-r __node:=...`` (or ``__name``).
    params : dict
        ``-p`` parameters, nested at the dots.
    """

    remaps: tuple[tuple[str, str], ...] = ()
    namespace: str | None = None
    node: str | None = None
    params: dict[str, Any] = field(default_factory=dict)

    @classmethod
    def parse(cls, argv: Sequence[str]) -> RosArgs:
        """Read ``[--ros-args] (-r|--remap FROM:=TO | -p|--param NAME:=VALUE)... [--]``.

        Raises
        ------
        InvalidParameterError
            An item that is none of these, or a rule without ``:=``.
        """
        items = list(argv)
        if items and items[0] == "--ros-args":
            items = items[1:]
        remaps: list[tuple[str, str]] = []
        namespace = node = None
        params: dict[str, Any] = {}
        k = 0
        while k < len(items):
            flag = items[k]
            if flag in ("--", "--ros-args"):
                k += 1
                continue
            if flag not in ("-r", "--remap", "-p", "--param") or k + 1 >= len(items):
                raise InvalidParameterError(
                    "--ros-args", flag, "-r FROM:=TO or -p NAME:=VALUE items"
                )
            rule = items[k + 1]
            source, sep, target = rule.partition(":=")
            if not sep or not source:
                raise InvalidParameterError(flag, rule, "NAME:=VALUE")
            if flag in ("-r", "--remap"):
                if source == "__ns":
                    namespace = target
                elif source in ("__node", "__name"):
                    node = target
                else:
                    _check_name(source, "-r")
                    _check_name(target, "-r")
                    remaps.append((source, target))
            else:
                keys = source.split(".")
                where = params
                for key in keys[:-1]:
                    where = where.setdefault(key, {})
                    if not isinstance(where, dict):
                        raise InvalidParameterError("-p", rule, "no value under a value")
                where[keys[-1]] = parse_value(target)
            k += 2
        return cls(tuple(remaps), namespace, node, params)

    def names(self, default_node: str, default_namespace: str = "/") -> NodeNames:
        """The node's :class:`NodeNames`, the command line's ``__node``/``__ns`` first."""
        return NodeNames(
            self.node or default_node, self.namespace or default_namespace, self.remaps
        )
