"""seaskim from Python (issue 25; docs/api.md): flights returning pandas DataFrames
(:mod:`gcs_tools.api.flights`: ``fly``, ``sim``, ``campaign``, ``load``) and a Gymnasium
environment on the same compiled plant (:mod:`gcs_tools.api.gym`). Users reach both as
``seaskim.fly(...)`` and ``seaskim.gym``; ``seaskim`` imports this package only when one of
its names is first used, so importing ``seaskim`` stays cheap (autopilot and sitl_plant import
it). Keyword arguments are the ``gcs`` commands' flags (:mod:`gcs_tools.api.keywords`)."""

from gcs_tools.api.flights import Flight, campaign, fly, load, records_frame, sim

__all__ = ["Flight", "campaign", "fly", "load", "records_frame", "sim"]
