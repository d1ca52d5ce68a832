"""seawalk's generated kernels against Pinocchio on the same URDF, to 1e-9."""

import json

import numpy as np

from common import pinocchio_eval, pinocchio_model, rel_err, seawalk, wrap

FIELDS = ["M", "h", "g", "O", "com", "J_com", "J_l", "J_r"]


def compare(samples, model, tol=1e-9):
    worst = {}
    for s in samples:
        ref = pinocchio_eval(model, np.array(s["y"]), np.array(s["yd"]), np.array(s["ydd"]))
        for f in FIELDS:
            worst[f] = max(worst.get(f, 0.0), rel_err(s[f], ref[f]))
        for f in ("sole_l", "sole_r"):
            a, b = np.array(s[f]), ref[f]
            d = np.concatenate([a[:2] - b[:2], [wrap(a[2] - b[2])]])
            worst[f] = max(worst.get(f, 0.0), float(np.max(np.abs(d))) / max(1.0, float(np.max(np.abs(b)))))
    bad = {k: v for k, v in worst.items() if not v < tol}
    assert not bad, f"disagreement with Pinocchio above {tol}: {bad}"
    return worst


def test_random_states_agree_with_pinocchio():
    r = seawalk("model", "eval", "--random", "60", "--seed", "1")
    samples = json.loads(r.stdout)["samples"]
    assert len(samples) == 60
    worst = compare(samples, pinocchio_model())
    print("worst relative error per field:", worst)


def test_state_file_round_trip(tmp_path):
    p = tmp_path / "s.json"
    y = [0.1, 0.9, 0.05, -0.3, 0.6, -0.3, -0.2, 0.4, -0.2]
    p.write_text(json.dumps({"samples": [{"y": y}]}))
    s = json.loads(seawalk("model", "eval", "--state", str(p)).stdout)["samples"]
    assert s[0]["y"] == y and s[0]["yd"] == [0.0] * 9
    compare(s, pinocchio_model())
