"""The soak (issue 14, ``make soak``): 60 s of crouch-to-stand with the fault schedule of configs/rig/soak.yaml.

Runs ``orthosis run-rig`` once, as a child process, with configs/rig/soak.yaml and
configs/rig/truth_soak.yaml, and prints: the wall time, the faults injected (dropped,
corrupted and delayed frames, the periods of the stuck sensor, e-stops) and the device
faults the host saw and survived (recovered from), the final state, the exit code, the
end time and the number of rows of the log, and the child's peak RSS
(``resource.getrusage(RUSAGE_CHILDREN).ru_maxrss``).  It exits 1 when the run did not end
as docs/rig.md says it should (exit 0, ``ready``, every period logged to the end).

Usage: ``python benchmarks/soak.py [--out DIR] [--model PATH] [--controller PATH] [extra run-rig args]``.
"""

from __future__ import annotations

import argparse
import json
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def main() -> int:
    """Run the soak, print its figures; 0 when it ended as expected."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=None, help="folder for soak.h5 (default: a temporary one)")
    ap.add_argument("--model", default=str(ROOT / "configs/paper/model.yaml"))
    ap.add_argument("--controller", default=str(ROOT / "configs/paper/mbc.yaml"))
    args, extra = ap.parse_known_args()
    with tempfile.TemporaryDirectory() as tmp:
        folder = args.out or Path(tmp)
        folder.mkdir(parents=True, exist_ok=True)
        out = folder / "soak.h5"
        cmd = [sys.executable, "-m", "orthosis_cli", "run-rig", "--model", args.model]
        cmd += ["--controller", args.controller, "-e", "crouch-to-stand"]
        cmd += ["--config", str(ROOT / "configs/rig/soak.yaml"), "--truth", str(ROOT / "configs/rig/truth_soak.yaml")]
        cmd += ["--out", str(out), "--overwrite", "--json", *extra]
        t0 = time.perf_counter()
        proc = subprocess.run(cmd, capture_output=True, text=True)
        wall = time.perf_counter() - t0
        rss_mb = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024.0  # KiB on Linux
        if not proc.stdout.strip():
            print(proc.stderr, file=sys.stderr)
            print(f"soak: run-rig exited {proc.returncode} without a summary")
            return 1
        summary = json.loads(proc.stdout)
        return report(summary, out, proc.returncode, proc.stderr, wall, rss_mb)


def report(summary: dict, out: Path, code: int, stderr: str, wall: float, rss_mb: float) -> int:
    """Print the soak's figures from the summary and the log; 0 when the run ended as expected.

    Parameters
    ----------
    summary : dict
        run-rig's ``--json`` summary.
    out : Path
        The run's HDF5 log.
    code : int
        run-rig's exit code.
    stderr : str
        Its stderr (the fault line, when it exited 8).
    wall : float
        Wall time of the child, s.
    rss_mb : float
        Peak RSS of the child, MiB.
    """
    import h5py
    import numpy as np

    from orthosis_cli.config import load
    from orthosis_cli.rig.config import RigConfig

    cfg = load(RigConfig, ROOT / "configs/rig/soak.yaml")
    duration = cfg.experiments.crouch_to_stand.duration_s
    with h5py.File(out) as fh:
        t = fh["host/t_s"][()]
        tick = fh["host/tick"][()]
        complete = bool(fh.attrs["complete"])
        events = [json.loads(e) for e in fh["events"][()]]
    host = summary["host"]
    stuck_on = [e["tick"] for e in events if e["name"] == "sensor-stuck"]
    stuck_off = [e["tick"] for e in events if e["name"] == "sensor-unstuck"]
    # an interval still open when the run ended counts to the last period
    stuck_off += [int(tick[-1])] * (len(stuck_on) - len(stuck_off))
    stuck_periods = sum(b - a for a, b in zip(stuck_on, stuck_off, strict=True))
    estops = sum(1 for e in events if e["source"] == "host" and e["kind"] == "command" and e["name"] == "estop")
    faults = summary["faults"]
    survived = [f for f in faults if f["recovered"]]
    gaps = int(np.sum(np.diff(tick) != 1))
    print(f"soak: {duration:g} s crouch-to-stand, configs/rig/soak.yaml + truth_soak.yaml, lock-step")
    print(f"wall time {wall:.1f} s ({duration / wall:.2f}x real time)")
    print(
        f"injected: {host['commands_dropped']} dropped, {host['commands_corrupted']} corrupted, "
        f"{host['commands_delayed']} delayed ({cfg.faults.delay_periods} periods) of "
        f"{host['commands_sent'] + host['commands_dropped'] + host['commands_delayed_unsent']} torque frames; "
        f"stuck sensor {stuck_periods} periods; {estops} e-stop(s)"
    )
    e2e = summary["device_e2e"]
    print(
        f"device E2E: {sum(e2e['crc_errors'].values())} CRC errors, {sum(e2e['counter_errors'].values())} "
        f"counter errors, {summary['device']['missed_command_periods']} missed command periods"
    )
    what = "; ".join(f"{','.join(f['faults'])} at {f['t_s']:.3f} s" for f in faults) or "none"
    print(f"device faults seen: {len(faults)} ({what}), survived {len(survived)}")
    print(f"final state: device {summary['device_state']}, host {summary['host_state']}; exit code {code}")
    print(f"log: {len(t)} rows, t = {t[0]:g} .. {t[-1]:.3f} s, {gaps} gaps in the ticks, complete={complete}")
    print(f"peak RSS {rss_mb:.0f} MiB")
    if code != 0:
        print(stderr.strip())
    ok = code == 0 and summary["device_state"] == "ready" and complete and gaps == 0 and t[-1] >= duration - 1e-9
    print("soak: as expected" if ok else "soak: NOT as expected (docs/rig.md, Soak)")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
