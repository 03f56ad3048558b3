"""Benchmark `ground` on a 1-million-transform ROS 2 log against mcap-ros2-support's own decode loop.

The log is a machine-tending cell written by mcap-ros2-support's writer: a 6-joint arm on /tf at
250 Hz (one TFMessage of 6 transforms per tick, as robot_state_publisher does), two
camera-estimated objects at 30 Hz with noise and latency, static transforms, events. In the same
run it times (a) `mcap_ros2.reader.read_ros2_messages` iterating every decoded message, and
(b) the whole `symbolctl.grounding.ground.ground_log` with the cell's config; medians of several runs.
Peak memory of grounding is measured in child processes for a quarter-length and a full-length
log, to show it is flat in the file's length.

    .venv/bin/python bench/bench_ground.py [--quick] [--repeats N]
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests"))

from fixtures_mcap import write_cell_log, write_config  # noqa: E402

ARM_HZ = 250.0
CAMERA_HZ = 30.0
TRANSFORMS_PER_S = ARM_HZ * 6 + CAMERA_HZ * 2


def write_log(path: Path, transforms: int) -> float:
    duration = transforms / TRANSFORMS_PER_S
    events = [(0.5, "start open_door"), (duration / 2, "grasp"), (duration - 1.0, "stop")]
    write_cell_log(path, duration_s=duration, arm_hz=ARM_HZ, camera_hz=CAMERA_HZ, events=events)
    return duration


def reference_decode(path: Path) -> int:
    from mcap_ros2.reader import read_ros2_messages
    n = 0
    for msg in read_ros2_messages(str(path)):
        n += 1
        _ = msg.ros_msg
    return n


def reference_decoded_messages(path: Path) -> int:
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    n = 0
    with open(path, "rb") as f:
        for _ in make_reader(f, decoder_factories=[DecoderFactory()]).iter_decoded_messages():
            n += 1
    return n


def raw_messages(path: Path) -> int:
    from mcap.reader import make_reader
    n = 0
    with open(path, "rb") as f:
        for _ in make_reader(f).iter_messages():
            n += 1
    return n


def ground(path: Path, config_path: Path) -> int:
    from symbolctl.config import load_config
    from symbolctl.grounding.ground import ground_log
    trace = ground_log([path], load_config(config_path))
    return len(trace.records)


def median_time(fn, repeats: int) -> tuple[float, object]:
    times, out = [], None
    for _ in range(repeats):
        t = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t)
    return statistics.median(times), out


def peak_rss_mb(path: Path, config_path: Path) -> float:
    code = (f"import resource, sys; sys.path.insert(0, {str(ROOT)!r}); from symbolctl.config import load_config; "
            "from symbolctl.grounding.ground import ground_log; "
            f"ground_log([{str(path)!r}], load_config({str(config_path)!r})); "
            "print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    return float(out.stdout.strip())


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="100k transforms instead of 1M")
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    transforms = 100_000 if args.quick else 1_000_000
    with tempfile.TemporaryDirectory() as tmp:
        tmp_path = Path(tmp)
        config = write_config(tmp_path)
        log = tmp_path / "cell.mcap"
        t = time.perf_counter()
        duration = write_log(log, transforms)
        print(f"wrote {log.stat().st_size / 1e6:.1f} MB, {transforms:,} transforms, {duration:.0f} s of "
              f"recording in {time.perf_counter() - t:.1f} s")
        t_read, messages = median_time(lambda: reference_decode(log), args.repeats)
        t_iter, _ = median_time(lambda: reference_decoded_messages(log), args.repeats)
        t_raw, _ = median_time(lambda: raw_messages(log), args.repeats)
        t_ground, records = median_time(lambda: ground(log, config), args.repeats)
        print(f"    mcap_ros2 read_ros2_messages:                {t_read:.2f} s  ({messages / t_read:,.0f} messages/s)")
        print(f"    make_reader + DecoderFactory, decoded msgs:  {t_iter:.2f} s  ({messages / t_iter:,.0f} messages/s)")
        print(f"    mcap iter_messages, no decoding (info):      {t_raw:.2f} s  ({messages / t_raw:,.0f} messages/s)")
        t_ref = min(t_read, t_iter)
        print(f"(a) mcap-ros2-support decode loop (the faster of the two): {t_ref:.2f} s  "
              f"({messages / t_ref:,.0f} messages/s, {transforms / t_ref:,.0f} transforms/s; {messages:,} messages)")
        print(f"(b) symbolctl ground_log, the whole grounding:             {t_ground:.2f} s  "
              f"({messages / t_ground:,.0f} messages/s, {transforms / t_ground:,.0f} transforms/s; "
              f"{records} trace records)")
        print(f"ratio (a)/(b): {t_ref / t_ground:.1f}x  (target >= 5x)")
        quarter = tmp_path / "quarter.mcap"
        write_log(quarter, transforms // 4)
        rss_q, rss_f = peak_rss_mb(quarter, config), peak_rss_mb(log, config)
        print(f"peak RSS of ground: {rss_q:.0f} MB for {transforms // 4:,} transforms, "
              f"{rss_f:.0f} MB for {transforms:,} (file {log.stat().st_size / 1e6:.0f} MB)")


if __name__ == "__main__":
    main()
