"""A Griffe extension for the API reference (mkdocs.yml): the compiled classes of the stub
declare their constructor as ``__new__`` (what pyo3 and ``mypy.stubtest`` need); Griffe reads a
class's signature and documented parameters from ``__init__``. For a class that defines
``__new__`` and no ``__init__`` of its own, this adds an ``__init__`` with ``__new__``'s
parameters (``cls`` becomes ``self``), so the class heading shows the real signature and a
parameter documented under a wrong name still fails the strict build."""

from __future__ import annotations

from typing import Any

import griffe


class NewAsInit(griffe.Extension):
    def on_class_members(self, *, cls: griffe.Class, **kwargs: Any) -> None:
        new = cls.members.get("__new__")
        if new is None or "__init__" in cls.members or not isinstance(new, griffe.Function):
            return
        params = list(new.parameters)
        if params and params[0].name == "cls":
            params[0] = griffe.Parameter("self", kind=params[0].kind)
        init = griffe.Function(
            "__init__", lineno=new.lineno, endlineno=new.endlineno, parent=cls,
            parameters=griffe.Parameters(*params), returns="None",
        )
        cls.set_member("__init__", init)
