"""The result convention of the public API.

Every analysis that the API and the CLI share returns a typed result: a dataclass with
named, typed fields (MPa, N, mm) and properties, and a ``to_dict()`` that is its JSON-ready
form, the object the CLI writes with ``--json`` and into ``--out``. A result also reads like
that form: ``result["sigma_load"]`` is ``result.to_dict()["sigma_load"]``, so code written
for one result (Janssen's) runs with another (the FE test's, the load history's, the DEM
push's) wherever both have the key.

Callers that need a plain dict (``json.dump``, a study method's ``{name: value}``, a report
table) call ``to_dict()``; the attributes are for code that wants the typed values (arrays,
the steps of a run).
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

__all__ = ["Result"]


class Result:
    """Base of the public results: typed fields, ``to_dict()``, and read access by key.

    A subclass implements :meth:`to_dict`; ``result[key]``, ``key in result``,
    ``result.get(key)``, ``result.keys()`` and iteration read that dict (built anew on each
    access: keep ``d = result.to_dict()`` when reading many keys).
    """

    __slots__ = ()

    def to_dict(self) -> dict[str, Any]:
        """The JSON-ready form (the CLI's ``--json`` object)."""
        raise NotImplementedError(f"{type(self).__name__}.to_dict")

    def __getitem__(self, key: str) -> Any:
        return self.to_dict()[key]

    def __contains__(self, key: object) -> bool:
        return key in self.to_dict()

    def __iter__(self) -> Iterator[str]:
        return iter(self.to_dict())

    def keys(self):
        return self.to_dict().keys()

    def get(self, key: str, default: Any = None) -> Any:
        return self.to_dict().get(key, default)
