"""Speed of inclino's batch update against VQF's C++ batch and Fusion's per-sample loop, on the
same 1 M samples in one run (BROAD trial 01 repeated; `pip install vqf imufusion`).
Run: python crates/inclino-py/bench/vs_peers.py [N]"""
import pathlib
import sys
import time

import numpy as np

import inclino

ROOT = pathlib.Path(__file__).resolve().parents[3]
n = int(sys.argv[1]) if len(sys.argv) > 1 else 1_000_000
log = inclino.read_log(ROOT / "data" / "broad" / "01_undisturbed_slow_rotation_A.csv.gz")
reps = -(-n // len(log["t"]))
gyr = np.ascontiguousarray(np.tile(log["gyr"], (reps, 1))[:n])
acc = np.ascontiguousarray(np.tile(log["acc"], (reps, 1))[:n])
rate = 285.7
dt = 1.0 / rate


def best(f, runs=3):
    times = []
    for _ in range(runs):
        t0 = time.perf_counter()
        f()
        times.append(time.perf_counter() - t0)
    return min(times)


rows = []
for name in ["default", "complementary", "madgwick", "vehicle"]:
    rows.append((f"inclino {name}", best(lambda: inclino.Filter(name, rate_hz=rate).update_batch(gyr, acc))))
try:
    import vqf

    rows.append(("vqf.VQF.updateBatch (C++)", best(lambda: vqf.VQF(dt).updateBatch(gyr, acc))))
    rows.append(("vqf.BasicVQF.updateBatch", best(lambda: vqf.BasicVQF(dt).updateBatch(gyr, acc))))
except ImportError:
    print("vqf not installed")
try:
    import imufusion

    m = min(n, 100_000)

    def fusion():
        ahrs = imufusion.Ahrs()
        ahrs.set_sample_period(dt)
        g_deg = np.degrees(gyr[:m])
        a_g = acc[:m] / 9.80665
        for i in range(m):
            ahrs.update_no_magnetometer(g_deg[i], a_g[i])

    rows.append((f"imufusion per-sample loop ({m} samples, scaled)", best(fusion, 1) * n / m))
except ImportError:
    print("imufusion not installed")
base = dict(rows)["vqf.VQF.updateBatch (C++)"] if any(r[0].startswith("vqf.VQF") for r in rows) else None
print(f"{n} samples")
for label, s in rows:
    ratio = f"  {base / s:5.2f}× VQF's speed" if base else ""
    print(f"{label:55s} {s * 1e9 / n:8.1f} ns/sample{ratio}")
