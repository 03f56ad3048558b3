"""The state a plan starts from: the symbolic state and world poses of a scene YAML, a trace or a pose log (MCAP,
ROS 1 bag, ROS 2 bag)."""

from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np

from symbolctl.errors import ConfigError
from symbolctl.formats import trace
from symbolctl.formats.config import Config
from symbolctl.formats.scene import Scene, load_scene
from symbolctl.formats.trace import State
from symbolctl.grounding import ground


def initial_scene(path: str | os.PathLike[str], config: Config, at_s: float | None = None
                  ) -> tuple[State, Scene | None]:
    """The symbolic state, and world poses where known, of a scene YAML, a trace or an MCAP log.

    A scene YAML gives both. A trace (.jsonl) gives its last state, and the poses of its last
    event or pose sample. An MCAP log is grounded up to `at_s` seconds from its start (default:
    its end), with every entity's pose at that instant.
    """
    path = Path(path)
    if at_s is not None and not (math.isfinite(at_s) and at_s >= 0):
        raise ConfigError(f"{path}: the scene time --at must be a finite number of seconds >= 0, got {at_s}")
    suffix = path.suffix.lower()
    if suffix in (".yaml", ".yml"):
        scene = load_scene(path, config)
        return ground.ground_scene(scene, config), scene
    from symbolctl.logs.sources import is_pose_log  # the log modules, loaded only for a log

    if suffix != ".jsonl" and not is_pose_log(path):
        raise ConfigError(f"{path}: a scene is a .yaml scene, a .jsonl trace or a pose log (.mcap, ROS 1 .bag, "
                          "ROS 2 bag directory or .db3)")
    tr = trace_of(path, config, end_s=at_s)
    states = tr.states()
    if not states:
        raise ConfigError(f"{path}: no symbolic state in it")
    posed = [r for r in tr.records if isinstance(r, (trace.Event, trace.PoseSample))]
    poses = tr.final_poses or (posed[-1].poses if posed else None)
    if poses is not None:
        poses = {k: (np.asarray(p, dtype=float), np.asarray(q, dtype=float)) for k, (p, q) in poses.items()}
    return states[-1][1], poses


def trace_of(path: str | os.PathLike[str], config: Config, end_s: float | None = None) -> trace.Trace:
    """The trace of a pose log (MCAP, ROS 1 bag, ROS 2 bag: `sources.is_pose_log`), grounded with `config` up to
    `end_s` seconds (default: its end), or of any other file read as a trace, checked to be made with `config`."""
    from symbolctl.logs.sources import is_pose_log  # the log modules, loaded only for a log

    path = Path(path)
    if path.suffix.lower() != ".jsonl" and is_pose_log(path):
        return ground.ground_log([path], config, end=end_s)
    tr = trace.read_trace(path)
    trace.check_trace_config(tr, config, path)
    return tr
