"""One registry of the items a notebook checks: exercises (functions) and questions (values).

Every :class:`Item` has a ``name`` unique across both kinds (it is the name of the student's
function or answer variable), the ``notebook`` that asks it, its ``points`` and a ``check``
that prints the verdict or raises :class:`~pdlib.checks.engine.CheckFailed`.
:func:`register` adds an item to :data:`ITEMS` and to the view of its family,
:data:`CATALOGUE` (exercises) or :data:`QUESTIONS` (questions), and refuses a name already
taken. The content modules (:mod:`pdlib.checks.content`) call it, one per exercise notebook.
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

#: The registry's families and the view each fills.
FAMILIES = ("exercise", "question")


@runtime_checkable
class Item(Protocol):
    """What the checks and the grader need of anything a notebook checks."""

    family: str  # "exercise" or "question"
    notebook: str
    points: int

    @property
    def name(self) -> str: ...

    def check(self, answer) -> None: ...


#: Every item by name, in the order registered (notebook by notebook).
ITEMS: dict[str, Item] = {}
#: The exercises (functions), by name.
CATALOGUE: dict = {}
#: The checked questions, by id.
QUESTIONS: dict = {}


def register(item):
    """Add ``item`` to :data:`ITEMS` and its family's view; return it.

    Raises
    ------
    ValueError
        If an item of either family already has that name, or the family is unknown.
    """
    family = getattr(item, "family", None)
    if family not in FAMILIES:
        raise ValueError(
            f"item must be an exercise or a question (family in {FAMILIES}), got family {family!r}"
        )
    name = item.name
    if name in ITEMS:
        raise ValueError(
            f"two items named {name}: an exercise's or question's name may be registered once"
        )
    ITEMS[name] = item
    (CATALOGUE if family == "exercise" else QUESTIONS)[name] = item
    return item
