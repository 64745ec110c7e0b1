"""The JSON API of ``pamleg explore``: ``/api/<command>`` answers what ``--json`` prints.

The API is given the command table (:class:`pamleg.app.commands.CommandSet`:
``pamleg explore`` hands it :data:`pamleg.cli.COMMAND_SET`; the server does not
import the command line).  Each endpoint of :data:`API_COMMANDS` parses its
query with the command's own parser (:meth:`~pamleg.app.commands.CommandSet.parser`:
the same types, ranges and messages) and calls the command's own JSON function
(its ``json_object``: :func:`pamleg.cli.stiffness_cmd.stiffness_json`, ...), so that
``json.loads`` of the answer equals ``json.loads`` of ``pamleg <command> ...
--json``.  Query keys are the command's long flags with ``-`` -> ``_``; a
flag without a value (``--ignore-limits``) takes ``1``/``true``/empty or
``0``/``false``; ``leg`` names a leg the server holds (a shipped leg, or the
one given at start-up), never a path.  Flags that read or write files
(``--schedule``, ``--out``) and ``--strict`` (an exit status) are not keys.

Five page helpers are not commands: ``/api/legs`` (the legs offered),
``/api/leg-info`` (a leg's muscles, pressure bounds, joint limits),
``/api/geometry`` (joint and muscle attachment points at a posture, for the
drawing: :func:`pamleg.geometry.kinematics.leg_points`,
:func:`pamleg.geometry.paths.attachment_points`), ``/api/foot-ellipse``
(the keys of ``stiffness``: the foot ellipse its ``K_q`` gives, Eq. 16 with
the coupling kept, :func:`pamleg.stiffness.ellipse.foot_stiffness_from_joint` and
:func:`pamleg.stiffness.ellipse.ellipse_from_stiffness`) and ``/api/plan-view``
(the keys of ``plan`` and ``sample``: the plan's answer made compact by
:func:`pamleg.server.planview.plan_view`, with the answers of
``ellipse-to-joint`` and ``stiffness`` at the sample: the page's redraw in one
request).
"""

from __future__ import annotations

import argparse
import threading
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from ..app.args import leg_from_args, posture_from_args, ranged
from ..app.commands import CommandSet
from ..app.jsonout import json_object
from ..app.lines import CommandLineError, one_line
from ..errors import PamlegError
from ..geometry.kinematics import jacobian, leg_points, require_regular
from ..geometry.paths import attachment_points, path_arrays
from ..io.legfile import SHIPPED_LEGS, shipped_leg
from ..model.leg import Leg
from ..model.ranges import POSTURE_DEG
from ..stiffness.ellipse import ellipse_from_stiffness, foot_stiffness_from_joint
from .planview import parse_sample, plan_view, sample_posture_deg

__all__ = ["API_COMMANDS", "EXCLUDED_FLAGS", "HELPERS", "Api", "ApiError", "Endpoint"]

#: Commands served as ``/api/<command>`` (a contract: at least these).
API_COMMANDS = ("stiffness", "ellipse-to-joint", "joint-to-ellipse", "plan", "realisable")
#: Long flags that are not query keys: files (``--schedule``, ``--out``), the exit status
#: (``--strict``), the output form (``--json``, ``--help``); ``leg`` is handled by name.
EXCLUDED_FLAGS = frozenset({"help", "json", "out", "schedule", "strict", "leg"})
#: Page helpers, not commands.
HELPERS = ("legs", "leg-info", "geometry", "foot-ellipse", "plan-view")
_TRUE, _FALSE = frozenset({"", "1", "true"}), frozenset({"0", "false"})


class ApiError(Exception):
    """A refused request: HTTP `status` and the one line (``pamleg: error: ...``).

    Parameters
    ----------
    status : int
        HTTP status code.
    line : str
        The message, one printable line.
    """

    def __init__(self, status: int, line: str):
        super().__init__(line)
        self.status, self.line = status, line


@dataclass(frozen=True)
class Endpoint:
    """One ``/api/<command>``: its query keys and the command's JSON function.

    Attributes
    ----------
    command : str
        The subcommand's name.
    keys : dict
        Query key -> (long flag, takes a value: ``'value'``, ``'flag'`` for a
        flag without one, ``'optional'`` for ``nargs='?'``, ``'append'`` for a
        repeatable one).
    json_object : callable
        ``json_object(args, leg) -> dict`` of the command module.
    """

    command: str
    keys: Mapping[str, tuple[str, str]]
    json_object: Callable[..., dict[str, Any]]

    def argv(self, query: Sequence[tuple[str, str]]) -> list[str]:
        """The command line of `query` (pairs in order), ``leg`` left out.

        Parameters
        ----------
        query : sequence of (str, str)

        Returns
        -------
        list of str
            ``--flag=value`` items, as ``pamleg <command>`` takes them.

        Raises
        ------
        ApiError
            400 for a key that is not one of :attr:`keys`, or a flag's value
            other than ``1``/``true``/empty or ``0``/``false``.
        """
        argv: list[str] = []
        for key, value in query:
            if key == "leg":
                continue
            if key not in self.keys:
                raise ApiError(400, f"pamleg: error: {self.command}: unknown query key "
                                    f"{one_line(key)!r}; the keys are leg, "
                                    + ", ".join(sorted(self.keys)))
            flag, kind = self.keys[key]
            if kind == "flag":
                if value.lower() not in _TRUE | _FALSE:
                    raise ApiError(400, f"pamleg: error: {self.command}: {key}: expected 1, "
                                        f"true or nothing (or 0, false), got {one_line(value)!r}")
                if value.lower() in _TRUE:
                    argv.append(flag)
            elif kind == "optional" and value == "":
                argv.append(flag)
            else:
                argv.append(f"{flag}={value}")
        return argv


def _endpoint(commands: CommandSet, name: str) -> Endpoint:
    parser = commands.parser(name)
    keys: dict[str, tuple[str, str]] = {}
    for action in parser._actions:  # noqa: SLF001 - argparse keeps its actions here
        longs = [s for s in action.option_strings if s.startswith("--")]
        if not longs:
            continue
        key = longs[0][2:].replace("-", "_")
        if key in EXCLUDED_FLAGS:
            continue
        kind = ("flag" if action.nargs == 0 else "optional" if action.nargs == "?"
                else "append" if isinstance(action, argparse._AppendAction) else "value")
        keys[key] = (longs[0], kind)
    cmd = commands.find(name)
    if cmd.json_object is not None:
        return Endpoint(name, keys, cmd.json_object)
    raise KeyError(f"pamleg {name} has no JSON function")


class Api:
    """The API over a fixed set of legs: answers ``(path, query) -> JSON object``.

    Parameters
    ----------
    commands : CommandSet
        The command table (:data:`pamleg.cli.COMMAND_SET`): every command of
        :data:`API_COMMANDS` with its parser and JSON function.
    leg : str, optional
        The start-up leg (``pamleg explore --leg``): a file or a shipped name,
        read once here; it is the leg of a request without ``leg``.  Default:
        the reference leg.

    Raises
    ------
    PamlegError
        The start-up leg cannot be read (one line).
    """

    def __init__(self, commands: CommandSet, leg: str | None = None):
        self.commands = commands
        self._start_arg = leg
        self.default_leg = leg_from_args(argparse.Namespace(leg=leg))
        self.default_label = "reference" if leg is None else leg
        self._legs: dict[str, Leg] = {}
        self._lock = threading.Lock()
        self.endpoints = {name: _endpoint(commands, name) for name in API_COMMANDS}
        #: Each command's parser, built once (a parse keeps no state in it; about 0.5 ms
        #: saved on every request).
        self.parsers = {name: commands.parser(name, raising=True) for name in API_COMMANDS}

    # ------------------------------------------------------------------ legs
    def leg(self, query: Sequence[tuple[str, str]], where: str) -> Leg:
        """The leg a request names (``leg=NAME``), or the start-up leg.

        Parameters
        ----------
        query : sequence of (str, str)
        where : str
            The endpoint, for the message.

        Returns
        -------
        Leg

        Raises
        ------
        ApiError
            400 for a name that is neither a shipped leg nor the start-up leg.
        """
        names = [v for k, v in query if k == "leg"]
        if not names:
            return self.default_leg
        name = names[-1]
        if name == self.default_label:
            return self.default_leg
        if name not in SHIPPED_LEGS:
            raise ApiError(400, f"pamleg: error: {where}: leg: {one_line(name)!r} is not a leg "
                                f"this server offers ({', '.join(self.leg_names())}); a path "
                                "is never read from a request")
        with self._lock:
            if name not in self._legs:
                self._legs[name] = shipped_leg(name)
            return self._legs[name]

    def leg_names(self) -> list[str]:
        """The legs a request may name: the start-up leg first, then the shipped ones.

        Returns
        -------
        list of str
        """
        return [self.default_label] + [n for n in SHIPPED_LEGS if n != self.default_label]

    def cli_leg(self, query: Sequence[tuple[str, str]]) -> list[str]:
        """The ``--leg`` flag of the command line equivalent to `query`.

        Parameters
        ----------
        query : sequence of (str, str)

        Returns
        -------
        list of str
            ``['--leg', X]`` or ``[]``.
        """
        names = [v for k, v in query if k == "leg"]
        name = names[-1] if names else self.default_label
        if name == self.default_label:
            return [] if self._start_arg is None else ["--leg", self._start_arg]
        return ["--leg", name]

    # ------------------------------------------------------------------ answers
    def answer(self, endpoint: str, query: Sequence[tuple[str, str]]) -> Any:
        """The JSON object of ``/api/<endpoint>?<query>``.

        Parameters
        ----------
        endpoint : str
            A command of :data:`API_COMMANDS`, or a page helper of :data:`HELPERS`.
        query : sequence of (str, str)
            Decoded query pairs, in order.

        Returns
        -------
        Any
            JSON-ready: dict, list, str, int, float (finite), bool, None.

        Raises
        ------
        ApiError
            404 for an unknown endpoint; 400 for bad input, with the line the
            command would print on stderr.
        """
        try:
            if endpoint in self.endpoints:
                return self._command(endpoint, self.leg(query, endpoint), query)
            if endpoint == "legs":
                self._only(endpoint, query, ())
                return {"default": self.default_label, "legs": self.leg_names()}
            if endpoint == "leg-info":
                self._only(endpoint, query, ("leg",))
                return self._leg_info(self.leg(query, endpoint))
            if endpoint == "foot-ellipse":
                return self._foot_ellipse(self.leg(query, endpoint), query)
            if endpoint == "plan-view":
                return self._plan_view(self.leg(query, endpoint), query)
            if endpoint == "geometry":
                self._only(endpoint, query, ("leg", "knee_deg", "hip_deg", "ignore_limits"))
                return self._geometry(self.leg(query, endpoint), query)
        except CommandLineError as exc:
            raise ApiError(400, exc.line) from None
        except PamlegError as exc:
            raise ApiError(400, f"pamleg: error: {one_line(str(exc))}") from None
        raise ApiError(404, f"pamleg: error: no endpoint /api/{one_line(endpoint)}; the "
                            "endpoints are " + ", ".join([*API_COMMANDS, *HELPERS]))

    def _command(self, name: str, leg: Leg, query: Sequence[tuple[str, str]]) -> Any:
        """The answer of command `name` (its parser, its JSON function) for `query`."""
        ep = self.endpoints[name]
        args = self.parsers[name].parse_args(ep.argv(query))
        return ep.json_object(args, leg)

    @staticmethod
    def _only(endpoint: str, query: Sequence[tuple[str, str]], keys: Sequence[str]) -> None:
        for key, _ in query:
            if key not in keys:
                raise ApiError(400, f"pamleg: error: {endpoint}: unknown query key "
                                    f"{one_line(key)!r}; the keys are "
                                    + (", ".join(keys) or "none"))

    @staticmethod
    def _leg_info(leg: Leg) -> dict[str, Any]:
        out: dict[str, Any] = {
            "source": leg.source, "legacy": leg.legacy,
            "muscle_names": list(leg.muscle_names),
            "muscles": {m.name: {"p_max": m.p_max, "joints": list(m.joints)}
                        for m in leg.muscles},
            "limits": {"knee": list(leg.limits.knee), "hip": list(leg.limits.hip)},
            "segments": {"l1": leg.segments.l1, "l2": leg.segments.l2, "l3": leg.segments.l3},
            "study": None if leg.study is None else {
                "a": leg.study.a, "b": leg.study.b, "theta_e": leg.study.theta_e},
            "has_takeoff": leg.takeoff is not None,
        }
        return json_object(out)

    def _foot_ellipse(self, leg: Leg, query: Sequence[tuple[str, str]]) -> dict[str, Any]:
        ep = self.endpoints["stiffness"]
        # the keys, values and messages of `stiffness`
        args = self.parsers["stiffness"].parse_args(ep.argv(query))
        K_q = ep.json_object(args, leg)["K_q"]                           # same as /api/stiffness
        knee, hip = posture_from_args(args, leg)
        require_regular(leg.segments, knee)
        K_F = foot_stiffness_from_joint(jacobian(leg.segments, knee, hip), K_q)  # Eq. (16)
        e = ellipse_from_stiffness(K_F)
        return json_object({"K_q": K_q, "K_F": K_F, "a": e.a, "b": e.b, "theta_e": e.theta_e,
                            "positive_definite": bool(e.positive_definite)},
                           ("a", "b", "theta_e"))

    def _plan_view(self, leg: Leg, query: Sequence[tuple[str, str]]) -> dict[str, Any]:
        keys = ("leg", "sample", *self.endpoints["plan"].keys)
        self._only("plan-view", query, keys)
        try:
            sample = parse_sample([v for k, v in query if k == "sample"])
        except ValueError as exc:
            raise ApiError(400, f"pamleg: error: plan-view: {exc}") from None
        rest = [(k, v) for k, v in query if k != "sample"]
        plan = self._command("plan", leg, rest)                # the answer of /api/plan
        if sample is None:
            return plan_view(plan)
        n = len(plan["t"])
        if sample >= n:
            raise ApiError(400, f"pamleg: error: plan-view: sample {sample} is outside the "
                                f"plan's samples 0..{n - 1}")
        knee, hip = sample_posture_deg(plan, sample)
        posture = [("knee_deg", knee), ("hip_deg", hip), ("ignore_limits", "1")]
        ellipse = [(k, v) for k, v in rest if k in ("a", "b", "theta_e_deg")]
        pressures = [("pressure", f"{name}={p[sample] / 1e6!r}")   # Pa -> MPa, the flag's unit
                     for name, p in plan["pressures"].items() if p[sample] is not None]
        at = {"ellipse_to_joint": self._command("ellipse-to-joint", leg, ellipse + posture),
              "stiffness": self._command("stiffness", leg, posture + pressures)}
        return plan_view(plan, sample, at)

    @staticmethod
    def _geometry(leg: Leg, query: Sequence[tuple[str, str]]) -> dict[str, Any]:
        values = dict(query)
        parse = ranged(POSTURE_DEG)
        posture: dict[str, float] = {}
        for key in ("knee_deg", "hip_deg"):
            flag = "--" + key.replace("_", "-")
            if key not in values:
                raise ApiError(400, f"pamleg: error: geometry: the following arguments are "
                                    f"required: {flag}")
            try:
                posture[key] = parse(values[key])
            except argparse.ArgumentTypeError as exc:
                raise ApiError(400, f"pamleg: error: geometry: argument {flag}: "
                                    f"{one_line(str(exc))}") from None
        ignore = values.get("ignore_limits", "0").lower()
        if ignore not in _TRUE | _FALSE:
            raise ApiError(400, "pamleg: error: geometry: ignore_limits: expected 1, true or "
                                f"nothing (or 0, false), got {one_line(ignore)!r}")
        args = argparse.Namespace(**posture, ignore_limits=ignore in _TRUE)
        knee, hip = posture_from_args(args, leg)
        pts = leg_points(leg.segments, knee, hip)                      # (4, 2)
        ends = attachment_points(path_arrays(leg.muscles, leg.segments.l2), knee, hip)
        return json_object({
            "posture": {"knee": knee, "hip": hip},
            "points": {n: pts[i] for i, n in enumerate(("hip", "knee", "ankle", "foot"))},
            "muscles": {m.name: {"origin": ends[0, i], "insertion": ends[1, i],
                                 "joints": list(m.joints)}
                        for i, m in enumerate(leg.muscles)},
        })
