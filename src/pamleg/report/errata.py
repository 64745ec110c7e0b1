"""pamleg's errata list and the report's appendix "Errata cited".

``docs/errata.md`` is the one list of every correction and convention pamleg
applies to the paper; the package ships a byte-identical copy,
``pamleg/data/errata.md``, which is what this module reads (a test keeps the
two equal).  Each entry is a level-2 heading ``## n. Title`` followed by its
text in plain Markdown (paragraphs, ``-`` lists, ```code```, ``**bold**``).
Everywhere in pamleg ``ERRATA n`` (also ``ERRATA n and m``) cites entry n.

The appendix is computed from the finished page: every number the page cites,
closed under the items' own citations, so that the report stands on its own.
"""

from __future__ import annotations

import functools
import re
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from html import escape
from importlib import resources
from types import MappingProxyType

__all__ = ["Erratum", "add_errata_appendix", "cited_numbers", "errata", "errata_appendix",
           "parse_errata", "with_errata_appendix"]

#: Where the shipped copy lives inside the package.
ERRATA_RESOURCE = "data/errata.md"

_HEADING = re.compile(r"^## (\d+)\. (.+?)[ \t]*$", re.MULTILINE)
_CITATION = re.compile(r"\bERRATA\s+(\d+(?:\s*(?:,|and)\s*\d+)*)")
_NUMBER = re.compile(r"\d+")
_INLINE = re.compile(r"`([^`]+)`|\*\*(.+?)\*\*|\*(.+?)\*")


@dataclass(frozen=True)
class Erratum:
    """One item of the errata list.

    Attributes
    ----------
    number : int
        The ``n`` of ``ERRATA n``.
    title : str
        The heading after ``n.``, Markdown.
    text : str
        The item's body, Markdown, without the heading.
    """

    number: int
    title: str
    text: str


def parse_errata(text: str) -> dict[int, Erratum]:
    """The items of an errata list, by number, in the order they appear.

    Parameters
    ----------
    text : str
        The Markdown list: items are ``## n. Title`` headings; anything
        before the first one is an introduction and is not returned.

    Returns
    -------
    dict of int to Erratum

    Raises
    ------
    ValueError
        If a number heads two items.
    """
    heads = list(_HEADING.finditer(text))
    out: dict[int, Erratum] = {}
    for i, m in enumerate(heads):
        n = int(m.group(1))
        if n in out:
            raise ValueError(f"errata entry {n} appears twice")
        end = heads[i + 1].start() if i + 1 < len(heads) else len(text)
        out[n] = Erratum(n, m.group(2), text[m.end():end].strip())
    return out


@functools.cache
def errata() -> Mapping[int, Erratum]:
    """pamleg's errata list, read from the package's copy of ``docs/errata.md``.

    Returns
    -------
    mapping of int to Erratum
        Read once per process.
    """
    text = resources.files("pamleg").joinpath(ERRATA_RESOURCE).read_text(encoding="utf-8")
    return MappingProxyType(parse_errata(text))


def cited_numbers(text: str) -> set[int]:
    """The item numbers `text` cites as ``ERRATA n`` (or ``ERRATA n and m``, ``n, m``).

    Parameters
    ----------
    text : str

    Returns
    -------
    set of int
    """
    return {int(n) for m in _CITATION.finditer(text) for n in _NUMBER.findall(m.group(1))}


def _inline(text: str) -> str:
    """Escape `text` and render its code spans, bold and italics as HTML."""
    out, pos = [], 0
    for m in _INLINE.finditer(text):
        out.append(escape(text[pos:m.start()], quote=False))
        code, bold, em = m.groups()
        out.append(f"<code>{escape(code, quote=False)}</code>" if code is not None
                   else f"<strong>{_inline(bold)}</strong>" if bold is not None
                   else f"<em>{_inline(em)}</em>")
        pos = m.end()
    out.append(escape(text[pos:], quote=False))
    return "".join(out)


def _blocks(text: str) -> str:
    """Paragraphs and ``-`` lists of an item's body as HTML."""
    html: list[str] = []
    para: list[str] = []
    items: list[list[str]] = []

    def flush() -> None:
        if para:
            html.append(f"<p>{_inline(' '.join(para))}</p>")
            para.clear()
        if items:
            lis = "".join(f"<li>{_inline(' '.join(it))}</li>" for it in items)
            html.append(f"<ul>{lis}</ul>")
            items.clear()

    for line in text.splitlines():
        if line.startswith("- "):
            if para:
                flush()
            items.append([line[2:].strip()])
        elif not line.strip():
            flush()
        elif items and line.startswith((" ", "\t")):
            items[-1].append(line.strip())
        else:
            if items:
                flush()
            para.append(line.strip())
    flush()
    return "".join(html)


def _closure(numbers: Iterable[int], items: Mapping[int, Erratum]) -> list[int]:
    """`numbers` and every item they cite in turn, sorted; refuses unknown numbers."""
    todo, seen = set(numbers), set()
    while todo:
        n = todo.pop()
        if n not in items:
            raise ValueError(f"ERRATA {n} is cited but docs/errata.md has no item {n}")
        seen.add(n)
        todo |= cited_numbers(items[n].title + "\n" + items[n].text) - seen
    return sorted(seen)


def errata_appendix(numbers: Iterable[int], items: Mapping[int, Erratum] | None = None) -> str:
    """The appendix "Errata cited": title and text of each item, as HTML.

    Parameters
    ----------
    numbers : iterable of int
        The items cited; the items those cite are added.
    items : mapping of int to Erratum, optional
        The errata list; pamleg's own (:func:`errata`) by default.

    Returns
    -------
    str
        An ``<h2>`` section; empty when `numbers` is empty.

    Raises
    ------
    ValueError
        If a number (or one an item cites) is not in the list.
    """
    items = errata() if items is None else items
    wanted = _closure(numbers, items)
    if not wanted:
        return ""
    parts = ['<h2 id="errata">Errata cited</h2><p>“ERRATA n” above cites entry n of pamleg’s '
             "errata list (<code>docs/errata.md</code>; installed as "
             "<code>pamleg/data/errata.md</code>), the corrections and conventions pamleg "
             "applies to the paper.  The entries cited in this report, and those they cite:</p>"]
    for n in wanted:
        e = items[n]
        parts.append(f'<section id="errata-{n}"><h3>ERRATA {n}. {_inline(e.title)}</h3>'
                     f"{_blocks(e.text)}</section>")
    return "".join(parts)


def add_errata_appendix(page: str, items: Mapping[int, Erratum] | None = None) -> str:
    """`page` with the appendix of the errata it cites inserted before ``</body>``.

    Parameters
    ----------
    page : str
        A finished HTML page.
    items : mapping of int to Erratum, optional
        The errata list; pamleg's own by default.

    Returns
    -------
    str

    Raises
    ------
    ValueError
        If `page` has no ``</body>`` or cites a number the list does not have.
    """
    at = page.rfind("</body>")
    if at < 0:
        raise ValueError("the page has no </body>")
    return page[:at] + errata_appendix(cited_numbers(page), items) + page[at:]


def with_errata_appendix(render: Callable[..., str]) -> Callable[..., str]:
    """Decorate a page renderer so that its page ends with the appendix "Errata cited".

    Parameters
    ----------
    render : callable
        Returns a finished HTML page.

    Returns
    -------
    callable
        Same signature and docstring as `render`.
    """
    @functools.wraps(render)
    def wrapped(*args, **kwargs) -> str:
        return add_errata_appendix(render(*args, **kwargs))

    return wrapped
