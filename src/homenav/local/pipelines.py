"""What a DWA is made of, as data: a trajectory generator, a list of critics, a chain of selectors.

A :class:`DWAPipeline` names its pieces and their parameters; :class:`homenav.local.dwa.DWA`
builds them. Three are built in (:data:`PIPELINES`):

* ``spec`` -- SPEC section 4 read literally: one period's dynamic window at constant velocities,
  heading judged at the rollout's end, clearance saturated at the sensing range, ``v / v_max``,
  SPEC's braking rule, and with no admissible sample: stop and turn toward the waypoint;
* ``paper`` -- the paper's method as homenav runs it (the reproduction's tables): ``spec`` with the
  five readings it needs to run at all (docs/dwa_study.md): heading judged at arrival (0.3 m),
  clearance saturated at 0.1 m, velocity saturated at the reachable speed, stall recovery, and the
  ``escape`` fallback;
* ``default`` -- what makes the robot arrive (docs/navigation.md): ``paper`` with ramped rollouts
  judged up to the goal, the along-rollout braking rule, rollouts that must leave a stop clear of
  walls (``terminal-brake``) and clear of the movers' lanes (``mover-lanes``), the clearance cap
  lowered to the room the route keeps, and the path, costmap, movers and oscillation critics.

A scenario's ``dwa`` mapping may name another pipeline (``pipeline: spec``) and change pieces of it
(:meth:`DWAPipeline.overridden`): ``generator: ramp`` or ``generator: {stop_at_goal: false}``;
``critics: {clearance: {cap_m: 0.2}, movers: {scale: 0.8}}`` changes the named critics (a list
replaces them all); ``selectors: [best, stop]`` replaces the chain.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

from homenav.errors import InvalidParameterError, shorten, unknown_name
from homenav.limits import check_value
from homenav.local.critics.base import CRITICS, POLICY_WEIGHTS


def _params(d: dict, what: str) -> tuple[tuple[str, Any], ...]:
    for k in d:
        if not isinstance(k, str):
            raise InvalidParameterError(f"{what} parameter names must be text, got {shorten(k)}")
    return tuple(sorted(d.items()))


@dataclass(frozen=True)
class Piece:
    """A generator or selector: its registry ``name`` and ``params``."""

    name: str
    params: tuple[tuple[str, Any], ...] = ()

    @classmethod
    def coerce(cls, item, what: str) -> Piece:
        """From a Piece, a name, ``(name, {params})`` or ``{"name": ..., **params}``."""
        if isinstance(item, Piece):
            return item
        if isinstance(item, str):
            return cls(item)
        if isinstance(item, dict):
            d = dict(item)
            if not isinstance(d.get("name"), str):
                raise InvalidParameterError(f"a DWA {what} needs a 'name', got {shorten(item)}")
            name = d.pop("name")
            return cls(name, _params(d, f"{what} '{name}'"))
        if isinstance(item, tuple | list) and len(item) == 2 and isinstance(item[0], str) \
                and isinstance(item[1], dict):
            return cls(item[0], _params(item[1], f"{what} '{item[0]}'"))
        raise InvalidParameterError(
            f"a DWA {what} is a name, (name, params) or a mapping, got {shorten(item)}")

    @property
    def kwargs(self) -> dict:
        return dict(self.params)

    def as_data(self) -> str | dict:
        return self.name if not self.params else {"name": self.name, **self.kwargs}


@dataclass(frozen=True)
class CriticSpec:
    """A critic of a pipeline: registry ``name``, ``scale`` and ``params``.

    ``scale`` is a fixed weight (>= 0), or ``"alpha"``, ``"beta"`` or ``"gamma"`` -- weighed each
    step by the weight policy (the paper's three terms) -- or None for a constraint (a critic that
    vetoes rollouts and has no term).
    """

    name: str
    scale: float | str | None = 1.0
    params: tuple[tuple[str, Any], ...] = ()

    @classmethod
    def coerce(cls, item) -> CriticSpec:
        """From a CriticSpec, a name, ``(name,)``, ``(name, scale)``, ``(name, scale, {params})`` or
        ``{"name": ..., "scale": ..., **params}``; a constraint's scale may be left out."""
        if isinstance(item, CriticSpec):
            spec = item
        elif isinstance(item, str):
            spec = cls(item, None if _is_veto(item) else 1.0)
        elif isinstance(item, dict):
            d = dict(item)
            name = d.pop("name", None)
            if not isinstance(name, str):
                raise InvalidParameterError(f"a DWA critic needs a 'name', got {shorten(item)}")
            scale = d.pop("scale", None if _is_veto(name) else 1.0)
            spec = cls(name, scale, _params(d, f"critic '{name}'"))
        elif isinstance(item, tuple | list) and 1 <= len(item) <= 3 and isinstance(item[0], str):
            name = item[0]
            scale = item[1] if len(item) > 1 else (None if _is_veto(name) else 1.0)
            params = item[2] if len(item) > 2 else {}
            if not isinstance(params, dict):
                raise InvalidParameterError(f"DWA critic '{name}' parameters must be a mapping, got "
                                            f"{shorten(params)}")
            spec = cls(name, scale, _params(params, f"critic '{name}'"))
        else:
            raise InvalidParameterError(
                "a DWA critic is a name, (name, scale), (name, scale, params) or a mapping, "
                f"got {shorten(item)}")
        spec.check()
        return spec

    def check(self) -> None:
        """The scale fits the critic's kind (module docstring); the critic builds."""
        if self.name not in CRITICS:
            raise unknown_name("DWA critic", self.name, CRITICS.names)
        if _is_veto(self.name):
            if self.scale is not None:
                raise InvalidParameterError(f"DWA critic '{self.name}' is a constraint: it takes no scale, "
                                            f"got {shorten(self.scale)}")
        elif isinstance(self.scale, str):
            if self.scale not in POLICY_WEIGHTS:
                raise unknown_name(f"policy weight for DWA critic '{self.name}'", self.scale, POLICY_WEIGHTS)
        elif self.scale is None or isinstance(self.scale, bool):
            raise InvalidParameterError(f"DWA critic '{self.name}' needs a scale (a weight >= 0 or one of "
                                        f"{', '.join(POLICY_WEIGHTS)}), got {shorten(self.scale)}")
        else:
            object.__setattr__(self, "scale", check_value("dwa.critics.*.scale", self.scale,
                                                          f"dwa.critics.{self.name}.scale"))
        self.build()  # an unknown parameter or a bad value fails here, naming it

    def build(self):
        return CRITICS.make(self.name, **dict(self.params))

    def as_data(self) -> dict:
        d: dict = {"name": self.name}
        if self.scale is not None:
            d["scale"] = self.scale
        return {**d, **dict(self.params)}


def _is_veto(name: str) -> bool:
    return name in CRITICS and bool(getattr(CRITICS.factory(name), "veto", False))


@dataclass(frozen=True)
class DWAPipeline:
    """A DWA's pieces (module docstring): ``generator``, ``critics`` (in scoring order) and the
    ``selectors`` chain."""

    generator: Piece = Piece("constant")
    critics: tuple[CriticSpec, ...] = ()
    selectors: tuple[Piece, ...] = (Piece("best"), Piece("stop"))

    def __post_init__(self) -> None:
        from homenav.local.generators import GENERATORS
        from homenav.local.selection import SELECTORS

        object.__setattr__(self, "generator", Piece.coerce(self.generator, "generator"))
        if self.generator.name not in GENERATORS:
            raise unknown_name("trajectory generator", self.generator.name, GENERATORS.names)
        for what, value in (("critics", self.critics), ("selectors", self.selectors)):
            if isinstance(value, str | dict) or not hasattr(value, "__iter__"):
                raise InvalidParameterError(f"DWA {what} must be a list, got {shorten(value)}")
        critics = tuple(CriticSpec.coerce(c) for c in self.critics)
        for w in POLICY_WEIGHTS:
            named = [c.name for c in critics if c.scale == w]
            if len(named) > 1:
                raise InvalidParameterError(f"policy weight {w} weighs one critic, not {', '.join(named)}")
        object.__setattr__(self, "critics", critics)
        sels = tuple(Piece.coerce(s, "selector") for s in self.selectors)
        for s in sels:
            SELECTORS.make(s.name, **s.kwargs)  # unknown names and parameters fail here
        object.__setattr__(self, "selectors", sels)

    @classmethod
    def of(cls, generator: Any = "constant", critics: Any = (),
           selectors: Any = ("best", "stop")) -> DWAPipeline:
        """A pipeline from loose parts: each as :meth:`Piece.coerce` / :meth:`CriticSpec.coerce` take it.

        Examples
        --------
        >>> DWAPipeline.of("ramp", [("heading", "alpha")], ["best"]).generator
        Piece(name='ramp', params=())
        """
        return cls(generator, critics, selectors)  # __post_init__ coerces each part

    def critic(self, name: str) -> CriticSpec:
        """The critic called ``name`` in this pipeline."""
        for c in self.critics:
            if c.name == name:
                return c
        raise InvalidParameterError(f"this DWA has no critic '{name}'; it has "
                                    f"{', '.join(c.name for c in self.critics) or '(none)'}")

    def overridden(self, changes: dict) -> DWAPipeline:
        """This pipeline with ``changes`` (the ``generator``, ``critics`` and ``selectors`` keys of
        a scenario's ``dwa`` mapping, module docstring) applied.

        Examples
        --------
        >>> p = PIPELINES["paper"].overridden({"critics": {"clearance": {"cap_m": 0.2}}})
        >>> p.critic("clearance").params
        (('cap_m', 0.2),)
        """
        kw: dict[str, Any] = {}
        if "generator" in changes:
            g = changes["generator"]
            if isinstance(g, dict) and "name" not in g:
                params = _params({**self.generator.kwargs, **g}, "generator")
                kw["generator"] = Piece(self.generator.name, params)
            elif isinstance(g, str):
                kw["generator"] = Piece(g, self.generator.params)
            else:
                kw["generator"] = g
        if "critics" in changes:
            kw["critics"] = self._critics_changed(changes["critics"])
        if "selectors" in changes:
            kw["selectors"] = changes["selectors"]
        return dataclasses.replace(self, **kw)

    def _critics_changed(self, change) -> tuple:
        if not isinstance(change, dict):
            return change  # a list: replaces them all (checked by __post_init__)
        out = []
        names = {c.name for c in self.critics}
        for name in change:
            if name not in names:
                raise InvalidParameterError(
                    f"dwa.critics.{shorten(name)}: this DWA has no such critic to change; its critics are "
                    f"{', '.join(c.name for c in self.critics)} (a list of critics replaces them all)")
        for c in self.critics:
            d = change.get(c.name)
            if d is None:
                out.append(c)
                continue
            if not isinstance(d, dict):
                raise InvalidParameterError(f"dwa.critics.{c.name} must be a mapping of its scale and "
                                            f"parameters, got {shorten(d)}")
            d = dict(d)
            scale = d.pop("scale", c.scale)
            out.append(CriticSpec(c.name, scale, _params({**dict(c.params), **d}, f"critic '{c.name}'")))
        return tuple(out)

    def as_data(self) -> dict:
        """The pipeline as plain data (the scenario file's ``dwa`` layout)."""
        return {"generator": self.generator.as_data(), "critics": [c.as_data() for c in self.critics],
                "selectors": [s.as_data() for s in self.selectors]}


_CONSTRAINTS_SPEC = (("collision",), ("braking", None, {"rule": "min-clearance"}))
_SPEC = DWAPipeline.of(
    generator=Piece("constant"),
    critics=(*_CONSTRAINTS_SPEC, ("heading", "alpha"), ("clearance", "beta"),
             ("velocity", "gamma", {"saturation": "none"})),
    selectors=("best", "stop"),
)
_PAPER = DWAPipeline.of(
    generator=("constant", {"arrival_radius_m": 0.3}),
    critics=(*_CONSTRAINTS_SPEC, ("heading", "alpha"), ("clearance", "beta", {"cap_m": 0.1}),
             ("velocity", "gamma", {"saturation": "reachable"})),
    selectors=("best", "stall-recovery", "escape", "stop"),
)
# candidate "K" of benchmarks/nav_study.py (docs/navigation.md)
_DEFAULT = DWAPipeline.of(
    generator=("ramp", {"arrival_radius_m": 0.3, "stop_at_goal": True}),
    critics=(("collision",), ("terminal-brake",), ("braking", None, {"rule": "along-rollout"}),
             ("mover-lanes", None, {"hold_s": 1.0, "commit_s": 2.0, "margin_m": 0.05}),
             ("heading", "alpha"), ("clearance", "beta", {"cap_m": 0.1, "route_cap": True}),
             ("velocity", "gamma", {"saturation": "reachable"}),
             ("progress", 1.0), ("path-distance", 0.2), ("costmap", 0.3), ("oscillation", 0.05),
             ("movers", 0.5)),
    selectors=("best", "stall-recovery", "escape", "stop"),
)
#: the built-in pipelines by name (module docstring)
PIPELINES: dict[str, DWAPipeline] = {"spec": _SPEC, "paper": _PAPER, "default": _DEFAULT}


def named_pipeline(name: str) -> DWAPipeline:
    """The built-in pipeline ``name`` (one of :data:`PIPELINES`).

    Examples
    --------
    >>> [c.name for c in named_pipeline("spec").critics]
    ['collision', 'braking', 'heading', 'clearance', 'velocity']
    """
    if not isinstance(name, str) or name not in PIPELINES:
        raise unknown_name("DWA pipeline", str(name), PIPELINES)
    return PIPELINES[name]
