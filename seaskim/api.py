"""seaskim's Python API, re-exported from :mod:`gcs_tools.api` (docs/api.md): ``fly``,
``sim``, ``campaign``, ``load`` and the :class:`Flight` they return.

Loaded only when ``seaskim.fly`` (or another of these names) is first used
(``seaskim.__getattr__``): nothing in seaskim imports it, and importing ``seaskim`` alone
(the autopilot and the plant do) imports no other package. This module and
:mod:`seaskim.gym` are the only seaskim modules that import gcs_tools."""

from gcs_tools.api.flights import Flight, campaign, fly, load, records_frame, sim

__all__ = ["Flight", "campaign", "fly", "load", "records_frame", "sim"]
