"""Benchmark `ground` on a 1-million-transform ROS 2 log against mcap-ros2-support's own decode loop.

The log is a machine-tending cell written by mcap-ros2-support's writer: a 6-joint arm on /tf at
250 Hz (one TFMessage of 6 transforms per tick, as robot_state_publisher does), two
camera-estimated objects at 30 Hz with noise and latency, static transforms, events. In the same
run, alternating, it times whole processes, start-up included: (a) mcap-ros2-support's decode loop
(`mcap_ros2.reader.read_ros2_messages`, and `make_reader` with its `DecoderFactory`, iterating every
decoded message: the faster of the two), and (b) `symbolctl ground LOG -c CONFIG -o TRACE`; medians
of several runs. Peak memory of grounding is measured in child processes for a quarter-length and a
full-length log, to show it is flat in the file's length. Beside it, (c): the same transforms as a ROS 1 bag
(rosbags' writer, genpy's messages: tests/fixtures_bags.py), grounded in the same loop; target: within 1.5x
the CDR log's time.

The event-less row is a log as real recordings are (issue 22): the same cell with the arm at 100 Hz
and no /demo/events, 1M transforms over 1,515 s, whose trace carries the TCP's kinematics for the
`kinematic` segmenter. It prints the same ratio, the peak RSS of the whole `symbolctl ground`
process (the trace's writing included) and the trace's size against the log's.

    .venv/bin/python bench/bench_ground.py [--quick] [--repeats N]
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests"))

from fixtures_bags import Ros1BagLog  # noqa: E402
from fixtures_mcap import write_cell_log, write_config  # noqa: E402

ARM_HZ = 250.0
EVENTLESS_ARM_HZ = 100.0
CAMERA_HZ = 30.0


def write_log(path: Path, transforms: int, events: bool = True, **kwargs) -> float:
    arm_hz = ARM_HZ if events else EVENTLESS_ARM_HZ
    duration = transforms / (arm_hz * 6 + CAMERA_HZ * 2)
    marks = [(0.5, "start open_door"), (duration / 2, "grasp"), (duration - 1.0, "stop")] if events else []
    write_cell_log(path, duration_s=duration, arm_hz=arm_hz, camera_hz=CAMERA_HZ, events=marks, **kwargs)
    return duration


DECODE_LOOPS = {
    "read_ros2_messages": ("import sys\nfrom mcap_ros2.reader import read_ros2_messages\nn = 0\n"
                           "for msg in read_ros2_messages(sys.argv[1]):\n    n += 1\n    _ = msg.ros_msg\nprint(n)\n"),
    "make_reader + DecoderFactory": ("import sys\nfrom mcap.reader import make_reader\n"
                                     "from mcap_ros2.decoder import DecoderFactory\nn = 0\n"
                                     "with open(sys.argv[1], 'rb') as f:\n"
                                     "    for _ in make_reader(f, decoder_factories=[DecoderFactory()])"
                                     ".iter_decoded_messages():\n        n += 1\nprint(n)\n"),
}


def child_env() -> dict[str, str]:
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    env.pop("PYTHONDONTWRITEBYTECODE", None)  # byte-code caching on, as for any installed program
    return env


def process_s(cmd: list[str]) -> tuple[float, float, str]:
    """Wall and CPU seconds (user + system, children included) of a process, and its stdout. On a shared machine
    the CPU time is the steadier of the two: a long process gets a smaller share of the cores than a short one."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t = time.perf_counter()
    out = subprocess.run(cmd, cwd=ROOT, env=child_env(), check=True, capture_output=True, text=True).stdout
    wall = time.perf_counter() - t
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, after.ru_utime + after.ru_stime - before.ru_utime - before.ru_stime, out


def bag_handover_cpu_s(bag: Path) -> dict[str, float]:
    """CPU seconds to hand over every message of a ROS 1 bag: rosbags' `rosbag1.Reader`, against symbolctl's scan
    (`logs/ros1_bag.py`), medians of 3 alternating rounds in this process."""
    from rosbags.rosbag1 import Reader

    from symbolctl.logs.ros1_bag import Ros1BagScan
    from symbolctl.logs.scanning import MessageBlock

    def rosbags_reader() -> int:
        with Reader(bag) as r:
            return sum(1 for _ in r.messages())

    def scan() -> int:
        return sum(len(b) for b in Ros1BagScan(bag).records() if isinstance(b, MessageBlock))

    out: dict[str, list[float]] = {"rosbags rosbag1.Reader": [], "symbolctl Ros1BagScan": []}
    for _ in range(3):
        for name, loop in (("rosbags rosbag1.Reader", rosbags_reader), ("symbolctl Ros1BagScan", scan)):
            t = time.process_time()
            loop()
            out[name].append(time.process_time() - t)
    return {name: statistics.median(v) for name, v in out.items()}


def peak_rss_mb(path: Path, config_path: Path) -> float:
    code = (f"import resource, sys; sys.path.insert(0, {str(ROOT)!r}); "
            "from symbolctl.formats.config import load_config; "
            "from symbolctl.grounding.ground import ground_log; "
            f"ground_log([{str(path)!r}], load_config({str(config_path)!r})); "
            "print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    return float(out.stdout.strip())


def process_peak_rss_mb(args: list[str]) -> float:
    """Peak RSS of a whole `symbolctl ARGS` process (its output written)."""
    code = ("import resource, runpy, sys\n"
            f"sys.argv = ['symbolctl', *{args!r}]\n"
            "try:\n    runpy.run_module('symbolctl', run_name='__main__')\nexcept SystemExit as e:\n"
            "    assert not e.code, e.code\n"
            "print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024)\n")
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, env=child_env(), capture_output=True, text=True,
                         check=True)
    return float(out.stdout.strip().splitlines()[-1])


def ground_cmd(log: Path, config: Path, trace: Path) -> list[str]:
    return [sys.executable, "-m", "symbolctl", "ground", str(log), "-c", str(config), "-o", str(trace)]


def timed(log: Path, config: Path, trace: Path, repeats: int, others: dict[str, list[str]] | None = None,
          ) -> tuple[dict[str, float], dict[str, float], int]:
    """Medians of wall and CPU seconds of each decode loop, of `ground` and of the `others` commands, alternating;
    the message count."""
    others = {"ground": ground_cmd(log, config, trace), **(others or {})}
    for cmd in others.values():
        process_s(cmd)  # byte-code caches written, file in the page cache
    times: dict[str, list[float]] = {name: [] for name in (*DECODE_LOOPS, *others)}
    cpu: dict[str, list[float]] = {name: [] for name in times}
    messages = 0
    for _ in range(repeats):
        for name, code in DECODE_LOOPS.items():
            seconds, cpu_s, out = process_s([sys.executable, "-c", code, str(log)])
            times[name].append(seconds)
            cpu[name].append(cpu_s)
            messages = int(out)
        for name, cmd in others.items():
            seconds, cpu_s, _ = process_s(cmd)
            times[name].append(seconds)
            cpu[name].append(cpu_s)
    return ({name: statistics.median(t) for name, t in times.items()},
            {name: statistics.median(t) for name, t in cpu.items()}, messages)


def eventless_row(tmp_path: Path, config: Path, transforms: int, repeats: int) -> None:
    log = tmp_path / "eventless.mcap"
    t = time.perf_counter()
    duration = write_log(log, transforms, events=False)
    print(f"\nevent-less: wrote {log.stat().st_size / 1e6:.1f} MB, {transforms:,} transforms, {duration:.0f} s of "
          f"recording (arm at {EVENTLESS_ARM_HZ:g} Hz, no /demo/events) in {time.perf_counter() - t:.1f} s")
    trace = tmp_path / "eventless.jsonl"
    median, median_cpu, messages = timed(log, config, trace, repeats)
    reference = min(DECODE_LOOPS, key=median.__getitem__)
    t_ref, t_ground = median[reference], median["ground"]
    rss = process_peak_rss_mb(ground_cmd(log, config, trace)[3:])
    size, log_size = trace.stat().st_size, log.stat().st_size
    print(f"(a) decode loop, whole process (the faster, {reference}): {t_ref:.2f} s, {median_cpu[reference]:.2f} s "
          f"CPU ({messages:,} messages)")
    print(f"(b) symbolctl ground, whole process:                {t_ground:.2f} s, {median_cpu['ground']:.2f} s CPU")
    print(f"event-less ratio (a)/(b): {t_ref / t_ground:.1f}x wall, "
          f"{median_cpu[reference] / median_cpu['ground']:.1f}x CPU (target >= 15x); peak RSS of the ground process "
          f"{rss:.0f} MB (target <= 150 MB); trace {size / 1e6:.2f} MB = {size / log_size:.3f} of the log's "
          f"{log_size / 1e6:.1f} MB (target <= 0.1)")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="100k transforms instead of 1M")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--rows", choices=("both", "evented", "eventless"), default="both")
    args = ap.parse_args()
    transforms = 100_000 if args.quick else 1_000_000
    with tempfile.TemporaryDirectory() as tmp:
        tmp_path = Path(tmp)
        config = write_config(tmp_path)
        if args.rows != "eventless":
            evented_row(tmp_path, config, transforms, args.repeats)
        if args.rows != "evented":
            eventless_row(tmp_path, config, transforms, args.repeats)


def evented_row(tmp_path: Path, config: Path, transforms: int, repeats: int) -> None:
    log = tmp_path / "cell.mcap"
    t = time.perf_counter()
    duration = write_log(log, transforms)
    print(f"wrote {log.stat().st_size / 1e6:.1f} MB, {transforms:,} transforms, {duration:.0f} s of "
          f"recording in {time.perf_counter() - t:.1f} s")
    bag = tmp_path / "cell.bag"
    t = time.perf_counter()
    write_log(bag, transforms, log_class=Ros1BagLog)
    print(f"wrote the same transforms as a ROS 1 bag: {bag.stat().st_size / 1e6:.1f} MB in "
          f"{time.perf_counter() - t:.1f} s")
    trace, bag_trace = tmp_path / "trace.jsonl", tmp_path / "bag.jsonl"
    median, median_cpu, messages = timed(log, config, trace, repeats,
                                         {"ground ROS 1 bag": ground_cmd(bag, config, bag_trace)})
    for name in DECODE_LOOPS:
        print(f"    mcap-ros2-support {name + ' process:':36s} {median[name]:6.2f} s, "
              f"{median_cpu[name]:6.2f} s CPU ({messages / median[name]:,.0f} messages/s)")
    reference = min(DECODE_LOOPS, key=median.__getitem__)
    t_ref, t_ground = median[reference], median["ground"]
    print(f"(a) mcap-ros2-support decode loop, whole process (the faster, {reference}): {t_ref:.2f} s, "
          f"{median_cpu[reference]:.2f} s CPU ({transforms / t_ref:,.0f} transforms/s; {messages:,} messages)")
    print(f"(b) symbolctl ground, whole process:                {t_ground:.2f} s, "
          f"{median_cpu['ground']:.2f} s CPU ({transforms / t_ground:,.0f} transforms/s)")
    print(f"ratio (a)/(b): {t_ref / t_ground:.1f}x wall, {median_cpu[reference] / median_cpu['ground']:.1f}x CPU "
          "(target >= 15x, whole processes, start-up included)")
    print(f"trace {trace.stat().st_size / 1e6:.3f} MB = {trace.stat().st_size / log.stat().st_size:.4f} of the log")
    t_bag, cpu_bag = median["ground ROS 1 bag"], median_cpu["ground ROS 1 bag"]
    same = trace.read_bytes().split(b"\n")[1:] == bag_trace.read_bytes().split(b"\n")[1:]
    print(f"(c) symbolctl ground, the same transforms as a ROS 1 bag: {t_bag:.2f} s, {cpu_bag:.2f} s CPU "
          f"({transforms / t_bag:,.0f} transforms/s); (c)/(b): {t_bag / t_ground:.2f}x wall, "
          f"{cpu_bag / median_cpu['ground']:.2f}x CPU (target <= 1.5x); the same trace: {same}")
    handover = bag_handover_cpu_s(bag)
    print("handing over the bag's messages: " + ", ".join(f"{name} {s:.2f} s CPU" for name, s in handover.items()))
    quarter = tmp_path / "quarter.mcap"
    write_log(quarter, transforms // 4)
    rss_q, rss_f = peak_rss_mb(quarter, config), peak_rss_mb(log, config)
    print(f"peak RSS of ground: {rss_q:.0f} MB for {transforms // 4:,} transforms, "
          f"{rss_f:.0f} MB for {transforms:,} (file {log.stat().st_size / 1e6:.0f} MB)")


if __name__ == "__main__":
    main()
