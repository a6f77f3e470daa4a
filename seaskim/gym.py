"""``seaskim.gym``: Gymnasium environments on the compiled plant and sensors every flight uses,
and the autopilot's laws as policies; re-exported from :mod:`gcs_tools.api.gym` (docs/api.md).
Needs the ``gym`` extra (``pip install 'seaskim[gym]'``: gymnasium). Nothing in seaskim
imports this module (see :mod:`seaskim.api`)."""

try:
    from gcs_tools.api.gym import (
        ACTION_FIELDS,
        OBS_FIELDS,
        AutopilotPolicy,
        SeaSkimEnv,
        SeaSkimVectorEnv,
    )
except ModuleNotFoundError as e:  # the gym extra
    if e.name != "gymnasium":
        raise
    raise ImportError("seaskim.gym needs gymnasium: pip install 'seaskim[gym]'") from e

__all__ = ["ACTION_FIELDS", "OBS_FIELDS", "AutopilotPolicy", "SeaSkimEnv", "SeaSkimVectorEnv"]
