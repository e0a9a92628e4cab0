"""`expert[:noise=F,horizon=H,search=gated|every,budget=B,firm=F,patience=P,miss_patience=P,aimed=A,chain=last|best,lead=L,order=wins|f1,memo=on|off,reach=on|off,ik=trf|scipy,cache=disk|memory|off,reuse=on|off,hold=on|off,press_depth=M]`:
the training-free planned expert (`rp1m_bench.experts.PlannedExpert`)."""

from __future__ import annotations

from rp1m_bench.errors import ActorError
from rp1m_bench.experts import PlannedExpert


def _on_off(value: str) -> bool:
    if value not in ("on", "off"):
        raise ValueError(f"{value!r} is not on or off")
    return value == "on"


OPTIONS = {"noise": float, "horizon": int, "search": str, "budget": int, "firm": float, "patience": int,
           "miss_patience": int, "aimed": int, "chain": str, "lead": int, "order": str, "memo": _on_off, "reach": _on_off,
           "ik": str, "cache": str, "reuse": _on_off, "hold": _on_off,
           "press_depth": float}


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
        return PlannedExpert(**{k: OPTIONS[k](v) for k, v in options.items()})  # it checks its options' values
    except ValueError as exc:
        raise ActorError(f"expert options: {exc}") from None
