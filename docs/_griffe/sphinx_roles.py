"""A griffe extension for the API pages: Sphinx roles in the docstrings as inline code.

The docstrings are numpydoc, read in the terminal and by ``help()`` as much as on the site,
and use Sphinx's ``:func:`~teleosand.sim.simulate``` roles. Markdown has no roles, so
mkdocstrings would print them as they are; here each becomes the code span Sphinx would show
(``simulate`` for a ``~`` target, the target as written otherwise), and an RST ``::`` that
introduces a literal block becomes ``:``. Loaded by ``mkdocs.yml``; docstrings are unchanged.
"""

from __future__ import annotations

import re
from typing import Any

import griffe

_ROLE = re.compile(
    r":(?:py:)?(?:func|class|mod|meth|attr|data|exc|obj|const|term|ref):`(?P<text>[^`]+)`"
)
_LITERAL = re.compile(r"(\S)::$", re.MULTILINE)


def _shown(match: re.Match[str]) -> str:
    text = match["text"].strip()
    explicit = re.fullmatch(r"(?P<title>.+?)\s*<(?P<target>[^>]+)>", text)
    if explicit:
        text = explicit["title"]
    elif text.startswith("~"):
        text = text[1:].rpartition(".")[2]
    return f"`{text}`"


def plain(docstring: str) -> str:
    """``docstring`` with its Sphinx roles as code spans and ``text::`` as ``text:``."""
    return _LITERAL.sub(r"\1:", _ROLE.sub(_shown, docstring))


class SphinxRoles(griffe.Extension):
    """Rewrite the roles of every docstring griffe loads (see the module docstring)."""

    def on_instance(self, *, obj: griffe.Object, **kwargs: Any) -> None:
        if obj.docstring is not None:
            obj.docstring.value = plain(obj.docstring.value)
