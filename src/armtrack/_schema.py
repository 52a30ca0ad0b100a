"""The one strict base of every file schema (scenario, sweep and tune files; private).

TOML has real booleans and numbers, so nothing is coerced ("no" is not a bool, true not a
number); unknown keys are refused (with a "did you mean" by each schema's formatter); a
parsed file is frozen.
"""

from __future__ import annotations

from pydantic import BaseModel, ConfigDict

__all__ = ["StrictModel"]


class StrictModel(BaseModel):
    """Base of every table of a scenario, sweep or tune file."""

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True)
