"""``tavc calibrate`` and ``tavc render``: the spatial backend's commands.

``tavc calibrate SCENARIO`` measures ``c[k, n]`` and traversal times in the spatial
simulation for ``n = 1..N`` robots dedicated to each circuit, fits the queueing model
to them (:mod:`tavc_sched.simulation.backends.spatial.calibrate`), checks the fitted model on
the queueing backend and writes a model file: the scenario with the fitted
``[queueing]`` table (provenance, seed, version, fit error per ``n``, measured and
modelled traversal times). With ``--tune-layout`` it first chooses ``[spatial] dwell`` and
``avoid_margin`` so that ``t[k, 3]`` is the paper's 72 s and ``t[k, 4] / t[k, 3]`` the
requested ratio.

``tavc render SCENARIO --out PNG`` draws the arena after ``--seconds`` of simulation
(Fig. 3 style); ``--gif`` writes an animation instead.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from tavc_sched._errors import ModelError
from tavc_sched.cli import _args
from tavc_sched.simulation.batch._interrupt import NOTHING_WRITTEN, interruptible


def _nothing(args: argparse.Namespace) -> str:
    return NOTHING_WRITTEN


def register(subparsers) -> None:
    """Add ``calibrate`` and ``render`` to the ``tavc`` command line."""
    cal = subparsers.add_parser(
        "calibrate", help="fit the queueing model to the spatial simulation",
        description=__doc__.split("\n\n")[1])
    cal.add_argument("scenario", help="scenario TOML file")
    cal.add_argument("--out", type=_args.out_file(("toml",)), metavar="TOML",
                     help="model file to write (TOML: the scenario with the fitted [queueing] "
                          "table); default: print only")
    cal.add_argument("--max-robots", type=_args.positive_int, default=6,
                     help="measure n = 1..N robots per circuit (default 6)")
    cal.add_argument("--hours", type=_args.positive_float, default=2.0,
                     help="simulated hours per trial and n (default 2)")
    cal.add_argument("--trials", type=_args.positive_int, default=2,
                     help="trials per n (default 2)")
    cal.add_argument("--seed", type=_args.seed, default=None,
                     help="seed, a non-negative integer (default: the scenario's)")
    cal.add_argument("--distribution", default="exponential",
                     choices=("exponential", "lognormal", "gamma", "deterministic"),
                     help="time distribution of the fitted model (default exponential, where "
                          "MVA is exact; the others are fitted on the queueing backend)")
    cal.add_argument("--model-hours", type=_args.positive_float, default=10.0,
                     help="hours per trial and n when the queueing backend fits or checks "
                          "the model (default 10)")
    cal.add_argument("--tune-layout", action="store_true",
                     help="first choose [spatial] dwell and avoid_margin (see docs/spatial.md)")
    cal.add_argument("--target-traversal", type=_args.seconds, default=None,
                     help="with --tune-layout (refused without it): t[k,3] in seconds "
                          "(default: the scenario's [spatial.calibration] target_t3_s, "
                          "72 s in spatial_base.toml: the paper's ~3000 traversals by six "
                          "robots in 10 h)")
    cal.add_argument("--target-ratio", type=_args.positive_float, default=None,
                     help="with --tune-layout (refused without it): t[k,4]/t[k,3] "
                          f"(default {DEFAULT_TARGET_RATIO:g})")
    cal.set_defaults(func=_calibrate)

    ren = subparsers.add_parser(
        "render", help="draw the spatial simulation (Fig. 3 style)",
        description="Simulate a scenario on the spatial backend and draw the arena, the "
                    "robots and their recent paths after --seconds (an image), or the whole "
                    "run as an animation (--gif).")
    ren.add_argument("scenario", help="scenario TOML file")
    ren.add_argument("--out", required=True, metavar="IMAGE",
                     type=_args.out_file((*_args.IMAGE_EXTENSIONS, "gif")),
                     help="image file to write (.png, .pdf, .svg, ...), or .gif with --gif")
    ren.add_argument("--seconds", type=_args.seconds, default=None,
                     help="simulated seconds (default 120 for an image, 60 for a GIF)")
    ren.add_argument("--gif", action="store_true", help="write an animation (needs pillow)")
    ren.add_argument("--seed", type=_args.seed, default=None,
                     help="seed, a non-negative integer (default: the scenario's)")
    ren.set_defaults(func=_render)


#: t[k,4]/t[k,3] that --tune-layout aims at by default (Eq. 10 needs more than w1/w2 = 1.1).
DEFAULT_TARGET_RATIO = 1.14


def _say(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


def _recorded_target(scenario: Any) -> float:
    """The t[k,3] a scenario's layout was tuned to (``[spatial.calibration]
    target_t3_s``): what a rerun of the tuning aims at unless told otherwise."""
    recorded = (scenario.spatial or {}).get("calibration", {}).get("target_t3_s")
    if recorded is None:
        raise ModelError("--tune-layout needs a target: this scenario records none "
                         "([spatial.calibration] target_t3_s); give --target-traversal "
                         "SECONDS (the paper's layout: 72)", file=scenario.file,
                         key="spatial.calibration.target_t3_s")
    return float(recorded)


@interruptible(_nothing)
def _calibrate(args: argparse.Namespace) -> int:
    import tomli_w

    from tavc_sched.simulation.backends.spatial.calibrate import (
        fit_queueing,
        measure_circuits,
        tune_layout,
    )
    from tavc_sched.simulation.backends.spatial.params import SpatialParams
    from tavc_sched.simulation.scenario import Scenario, load_scenario
    from tavc_sched.simulation.theory.queueing_model import check_eq10_eq11

    if not args.tune_layout:
        for flag, value in (("--target-traversal", args.target_traversal),
                            ("--target-ratio", args.target_ratio)):
            if value is not None:  # it would be ignored without a word
                raise ModelError("only applies with --tune-layout (add it, or leave "
                                 f"{flag} out)", key=flag)
    if args.target_ratio is None:
        args.target_ratio = DEFAULT_TARGET_RATIO
    scenario = load_scenario(args.scenario)
    seed = args.seed if args.seed is not None else scenario.seed
    if args.tune_layout:
        target = args.target_traversal or _recorded_target(scenario)
        _say(f"tuning [spatial] dwell and avoid_margin: t3 = {target:g} s, "
             f"t4/t3 = {args.target_ratio:g}")
        tuned = tune_layout(scenario, target_s=target, target_ratio=args.target_ratio,
                            hours=args.hours, trials=max(2, args.trials), rng=seed,
                            progress=_say)
        params = SpatialParams.from_mapping(scenario.spatial, file=scenario.file)
        record = {k: v for k, v in tuned.items() if k != "evaluations" and v is not None}
        provenance = (
            f"tavc calibrate --tune-layout (seed {seed}): dwell by Brent's method so that "
            f"3 robots per circuit average t3 = {target:g} s (paper: ~3000 traversals by 6 "
            f"robots in 10 h), avoid_margin by an outer Brent search so that t4/t3 = "
            f"{args.target_ratio:g}; {_args.plural(tuned['trials'], 'trial')} x "
            f"{tuned['hours']:g} h per "
            f"evaluation, common random numbers; measured t3 = {tuned['t_n']:.2f} s, "
            f"t4 = {tuned['t_next']:.2f} s.")
        spatial = {**params.to_mapping(), "dwell": tuned["dwell"],
                   "avoid_margin": tuned["avoid_margin"], "provenance": provenance,
                   "calibration": record}
        data = scenario.to_mapping()
        data["spatial"] = SpatialParams.from_mapping(spatial, file=None).to_mapping()
        scenario = Scenario.from_mapping(data, file=scenario.file)
    names = scenario.circuit_names
    _say(f"measuring c[k, n] for n = 1..{args.max_robots} ({args.trials} x {args.hours:g} h each)")
    m = measure_circuits(scenario, args.max_robots, hours=args.hours, trials=args.trials,
                         rng=seed, progress=_say)
    _say(f"fitting {args.distribution} times; the queueing backend checks the fit "
         f"({args.trials} x {args.model_hours:g} h per n)")
    fit = fit_queueing(scenario, m, distribution=args.distribution, hours=args.model_hours,
                       trials=args.trials, rng=seed, progress=_say)
    cols = ["circuit", "n", "predicted_c", "rel_error", "model_t_s", "model_sd_s"]
    table = m.table(names).merge(fit.table(names)[cols])
    print(table.to_string(index=False, float_format=lambda v: f"{v:.3f}"))
    if args.max_robots >= 4:
        chk = check_eq10_eq11(m.t, [c.value for c in scenario.circuits])
        ratios = ", ".join(f"{n}: {r:.3f}" for n, r in zip(names, chk["t4_over_t3"], strict=True))
        print(f"measured t4/t3: {ratios}; Eq. 10 {'holds' if chk['eq10'] else 'FAILS'} "
              f"(margin {chk['eq10_margin']:.3f}), Eq. 11 "
              f"{'holds' if chk['eq11'] else 'FAILS'} (margin {chk['eq11_margin']:.3f})")
    print(f"fit: congestion {fit.params.congestion:.4f}, service "
          + ", ".join(f"{k} {v['source']:.2f} s" for k, v in fit.params.service.items())
          + f", cv {fit.params.cv:.3f}; rms relative error {fit.rms_relative_error:.4f}")
    if args.out:
        data = scenario.to_mapping()
        data["queueing"] = fit.params.to_mapping()
        from tavc_sched._io import write_text

        write_text(args.out, tomli_w.dumps(data))
        _say(f"wrote {args.out}")
    return 0


@interruptible(_nothing)
def _render(args: argparse.Namespace) -> int:
    from tavc_sched.simulation.backends.spatial.render import render_gif, render_png
    from tavc_sched.simulation.scenario import load_scenario

    is_gif = Path(args.out).suffix.lower() == ".gif"
    if is_gif != bool(args.gif):
        raise ModelError("an animation is written as .gif with --gif; an image as .png, .pdf, "
                         f"... without it (got {Path(args.out).name}"
                         f"{' with' if args.gif else ' without'} --gif)", key="--out")
    scenario = load_scenario(args.scenario)
    seed = args.seed if args.seed is not None else scenario.seed
    if args.gif:
        out = render_gif(scenario, args.out, seconds=args.seconds or 60.0, rng=seed)
    else:
        out = render_png(scenario, args.out, seconds=args.seconds or 120.0, rng=seed)
    _say(f"wrote {out}")
    return 0
