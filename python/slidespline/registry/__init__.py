"""Every constraint kind, defined once.

An entry says, for one kind: its Python handle class, its scene-file fields (key, what is
checked, required or not), how a scene entry becomes a handle (``build``), how a live handle
becomes a scene entry again (``save``), the names of the free parameters it owns (``free``), the
property a script path may drive (``path_property``) and what a picture draws for it
(``marker``). Scene validation (``scene.schema``), scene build (``scene.build``), save
(``scene.io``), the frame capture of render and viewer (``frame``) and ``slidespline info`` read
these entries; none of them dispatches on a kind's name. Adding a kind = one ``_kind(...)`` call
in ``kinds`` plus its handle class (``base``: the vocabulary, ``Field``, ``Kind``, ``KINDS``).

Field checks (interpreted by ``scene.schema``): ``body`` (a body name), ``curve`` / ``surface``
(a body of that sort), ``where`` (``s`` on a curve body, ``uv`` on a surface body), ``at`` (the
same, for side ``a`` or ``b`` of a link), ``param`` (a number in [0, 1]), ``uv`` (a pair in
[0, 1]), ``vector``, ``nonzero`` (a non-zero vector), ``axes``, ``on_exit``, ``bool``, ``index``
(a control-point index of the body) and ``ref`` (the name of a constraint of the kinds in
``refs``).
"""

from . import kinds  # noqa: F401 (registers every kind, in this order)
from .base import AXES_CHOICES, KINDS, ON_EXIT, Field, Kind, free_names, kind_of

__all__ = ["Field", "Kind", "KINDS", "kind_of", "free_names", "AXES_CHOICES", "ON_EXIT"]
