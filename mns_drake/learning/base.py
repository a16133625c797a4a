"""scikit-learn's parameter convention for mns-drake's estimators."""

from __future__ import annotations

import inspect


class Estimator:
    """Hyper-parameters are the constructor's keyword arguments, stored
    under their own names; learned attributes end in ``_``.
    ``get_params``/``set_params`` read and write the former only (never a
    learned attribute or a private cache), as scikit-learn's do."""

    @classmethod
    def _param_names(cls) -> list[str]:
        signature = inspect.signature(cls.__init__)
        return [name for name, p in signature.parameters.items()
                if name != "self" and p.kind in (p.KEYWORD_ONLY,
                                                 p.POSITIONAL_OR_KEYWORD)]

    def get_params(self, deep: bool = False) -> dict:
        """The hyper-parameters, by name (``deep`` is scikit-learn's
        signature; the estimators here hold none of their own)."""
        return {name: getattr(self, name) for name in self._param_names()}

    def set_params(self, **params):
        """Sets hyper-parameters by name; returns self."""
        allowed = self._param_names()
        for name, value in params.items():
            if name not in allowed:
                raise ValueError(f"{type(self).__name__} has no parameter "
                                 f"{name!r} (it has: {', '.join(allowed)})")
            setattr(self, name, value)
        return self
