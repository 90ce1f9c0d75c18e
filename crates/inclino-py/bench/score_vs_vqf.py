"""Score inclino's default filter and VQF on a BROAD trial with BROAD's metric (`pip install vqf`); run from the repository root."""
import numpy as np, inclino, vqf
log = inclino.read_log("data/broad/01_undisturbed_slow_rotation_A.csv.gz")
scored = log["movement"] & (log["t"] >= log["t"][0] + 10) & np.isfinite(log["quat"][:, 0])
ours = inclino.Filter("default").update_batch(log["gyr"], log["acc"], t=log["t"])["quat"]
theirs = vqf.VQF(float(np.median(np.diff(log["t"])))).updateBatch(log["gyr"], log["acc"])["quat6D"]
for name, q in [("inclino default", ours), ("VQF", theirs)]:
    e = inclino.inclination_error_deg(log["quat"][scored], q[scored])
    print(f"{name}: {np.sqrt(np.mean(e ** 2)):.3f}° inclination RMSE")
print(inclino.evaluate("data/broad/01_undisturbed_slow_rotation_A.csv.gz")["inclination_rmse_deg"])
