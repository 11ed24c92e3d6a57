"""Planners by name, as the command line gives them: the rules of `l2e.explore.planners` and the
learned policy (`l2e[@T][:CHECKPOINT]`, `l2e-greedy`, `l2e-q`, ensembles)."""

from __future__ import annotations

import difflib

from l2e.explore.planners import NearestFrontierInformationGain, Planner
from l2e.explore.tour import RULES, TourConfig, TourPlanner

LEARNED = ("l2e", "l2e-hold", "l2e-better", "l2e-greedy", "l2e-q")
"""the learned planners' names: the policy sampled as in training, sampled with its goal kept
until reached or gone, sampled leaving its goal only for a preferred one, its argmax, and the
critics' argmax"""
SAMPLED_KEEPING = {"l2e": None, "l2e-hold": "reached", "l2e-better": "preferred"}
"""the sampled learned planners and how each keeps its goal (common.policy.KEEP_GOAL; None: as
the checkpoint's actors did in training, "never" unless actors.keep_goal said otherwise)"""


def make_planner(spec: str) -> Planner:
    """`nf`, `ig`, `rs`, `nfig`, `nfig:LAMBDA`, `tour`, `tour:DETOUR_WEIGHT`, or the learned policy: `l2e[@T][:CHECKPOINT]`
    (actions drawn from it, seeded per episode, at temperature T or the one the checkpoint records;
    T 0 is argmax; its goal kept as its actors kept it in training, actors.keep_goal)
    or `l2e-hold[/N][@T][:CHECKPOINT]` (the same, its goal kept until reached or gone, or with /N
    for N decisions at most, then drawn again: common.policy.GoalKeeper) or
    `l2e-better[@T][:CHECKPOINT]` (the same, its goal left only for one the policy prefers) or
    `l2e-greedy[:CHECKPOINT]` (argmax) or `l2e-q[:CHECKPOINT]` (argmax of the critics' min(Q1,
    Q2)). `CHECKPOINT+CHECKPOINT+...` makes an ensemble: the mean of the members' distributions."""
    name, _, argument = spec.partition(":")
    if name == "nfig" and argument:
        try:
            return NearestFrontierInformationGain(lambda_m=float(argument))
        except ValueError:
            raise ValueError(
                f"planner '{spec}': lambda must be a number >= 0, got '{argument}'"
            ) from None
    if name == "tour":
        if not argument:
            return TourPlanner()
        try:
            return TourPlanner(TourConfig(detour_weight=float(argument)))
        except ValueError:
            raise ValueError(
                f"planner '{spec}': the detour weight must be a number >= 0 or inf, got '{argument}'"
            ) from None
    name, at, temperature = name.partition("@")
    name, recheck = _recheck(spec, name)
    if at and name not in SAMPLED_KEEPING:
        raise ValueError(
            f"planner '{spec}': only the sampled policy has a temperature (l2e@T, l2e-hold@T, "
            "l2e-better@T)"
        )
    if name in LEARNED:
        return _learned_planner(spec, name, argument, temperature, recheck)
    if name not in RULES:
        close = difflib.get_close_matches(name, [*RULES, *LEARNED], n=1)
        hint = f"; did you mean '{close[0]}'?" if close else ""
        raise ValueError(
            f"unknown planner '{spec}'{hint} (planners: nf, ig, nfig[:LAMBDA], rs, tour[:DETOUR_WEIGHT], l2e[@T][:PATH], l2e-hold[/N][@T][:PATH], l2e-better[@T][:PATH], l2e-greedy[:PATH], l2e-q[:PATH])"
        )
    return RULES[name]()


def _learned_planner(
    spec: str, name: str, argument: str, temperature_text: str, recheck: int | None
) -> Planner:
    """The learned planner `name` (one of LEARNED) over the checkpoint(s) of `argument`."""
    # torch comes in only here: a rule's episode starts without its 1.7 s of imports
    from l2e.evaluation.policy_planner import PolicyEnsemble, PolicyPlanner

    sampled, temperature = name in SAMPLED_KEEPING, _temperature(spec, temperature_text)
    keep_goal = SAMPLED_KEEPING[name] if name in SAMPLED_KEEPING else "never"
    paths = argument.split("+") if argument else [None]
    if "" in paths:
        raise ValueError(f"planner '{spec}': an empty checkpoint path in '{argument}'")
    members = [
        PolicyPlanner.from_checkpoint(
            path,
            sampled=sampled,
            temperature=temperature,
            by_value=name == "l2e-q",
            keep_goal=keep_goal,
            recheck_decisions=recheck,
        )
        for path in paths
    ]
    if len(members) == 1:
        return members[0]
    return PolicyEnsemble(members, sampled=sampled, keep_goal=keep_goal, recheck_decisions=recheck)


def _recheck(spec: str, name: str) -> tuple[str, int | None]:
    """`l2e-hold/N`: the name and N, a whole number of decisions >= 1 (None when there is none)."""
    name, slash, text = name.partition("/")
    if not slash:
        return name, None
    if name != "l2e-hold":
        raise ValueError(f"planner '{spec}': only l2e-hold takes /N (a recheck every N decisions)")
    if not text.isdigit() or int(text) < 1:
        raise ValueError(
            f"planner '{spec}': N of l2e-hold/N must be a whole number >= 1, got '{text}'"
        )
    return name, int(text)


def _temperature(spec: str, text: str) -> float | None:
    """The T of `l2e@T`: a number >= 0, 0 being argmax (None when the spec names none)."""
    if not text:
        return None
    try:
        value = float(text)
    except ValueError:
        value = float("nan")
    if not value >= 0:
        raise ValueError(f"planner '{spec}': temperature must be a number >= 0, got '{text}'")
    return value
