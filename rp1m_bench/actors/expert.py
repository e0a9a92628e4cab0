"""`expert[:noise=F,horizon=H,search=gated|every,budget=B,cache=disk|memory|off,reuse=on|off,hold=on|off]`:
the training-free planned expert (`rp1m_bench.experts.PlannedExpert`)."""

from __future__ import annotations

from rp1m_bench.errors import ActorError
from rp1m_bench.experts import PlannedExpert

OPTIONS = {"noise": float, "horizon": int, "search": str, "budget": int, "cache": str, "reuse": str, "hold": str}


def make_expert_actor(arg: str) -> PlannedExpert:
    """Parses the options after `expert:`; ActorError names an unknown or malformed one."""
    items = [item for item in arg.split(",") if item]
    bad = [item for item in items if "=" not in item]
    if bad:
        raise ActorError(f"expert options are name=value; got {bad}")
    options = dict(item.split("=", 1) for item in items)
    unknown = set(options) - set(OPTIONS)
    if unknown:
        raise ActorError(f"expert options are {', '.join(k + '=' for k in OPTIONS)}; got {sorted(unknown)}")
    try:
        values = {k: OPTIONS[k](v) for k, v in options.items()}
    except ValueError as exc:
        raise ActorError(f"expert options: {exc}") from None
    return PlannedExpert(**values)
