"""Bad inputs raise Python exceptions with clear messages and never crash the interpreter:
a child interpreter feeds every kind of bad input and must exit normally."""

from __future__ import annotations

import subprocess
import sys
import textwrap

CHILD = textwrap.dedent(
    r'''
    import sys
    import gymnasium as gym
    import numpy as np
    import dribble

    refused = []

    def expect(kind, fn, *words):
        try:
            fn()
        except kind as e:
            msg = str(e)
            assert all(w in msg for w in words), (kind, msg, words)
            refused.append(type(e).__name__)
            return
        raise AssertionError(f"no {kind.__name__} for {fn}")

    weights = sys.argv[1]
    env = dribble.DribbleEnv()
    expect(gym.error.ResetNeeded, lambda: env.step(0), "reset")
    env.reset(seed=1)
    expect(ValueError, lambda: env.step(7), "action 7")
    expect(ValueError, lambda: env.step(-(2**80)), "action")
    expect(ValueError, lambda: env.step(np.float64(1.0)), "action")
    expect(ValueError, lambda: env.step(np.array([1, 2])), "action")
    expect(ValueError, lambda: dribble.DribbleEnv(max_cycle=1), "max_cycle")
    expect(ValueError, lambda: dribble.DribbleEnv(skills={"holder_rule": "yes"}), "skills.holder_rule")
    expect(ValueError, lambda: dribble.DribbleEnv(server={"ball_decay": float("nan")}), "ball_decay")
    expect(ValueError, lambda: env.reset(options={"config_index": 10**12}), "config_index")
    v = dribble.DribbleVectorEnv(4, threads=2)
    v.reset(seed=3)
    expect(ValueError, lambda: v.step(np.full(4, 0.5)), "dtype")
    expect(ValueError, lambda: v.step(np.zeros((2, 2), dtype=int)), "shape")
    expect(ValueError, lambda: v.step(np.array([0, 1, 2, 2**40])), "action")
    t = dribble.TileCoder([1.0, 1.0], 8, capacity=8)
    t.indices([0.0, 0.0])
    expect(dribble.TableFull, lambda: t.indices([5.0, 5.0]), "full")
    expect(ValueError, lambda: t.indices([np.nan, 0.0]), "not finite")
    expect(ValueError, lambda: t.indices_batch(np.zeros((3, 5))), "shape")
    expect(ValueError, lambda: t.indices(np.array(["x", "y"])), "real numbers")
    expect(ValueError, lambda: dribble.TileCoder([1.0], 2**20), "tilings")
    expect(ValueError, lambda: dribble.TileCoder.from_bytes(b"\x89DRBTIL\n" + b"\0" * 40), "tile coder")
    p = dribble.load_policy(weights)
    expect(ValueError, lambda: p(np.array([0, 1, 2, np.inf, 4])), "not finite")
    expect(ValueError, lambda: p.q_values(np.zeros(6)), "shape")
    with open(sys.argv[2], "wb") as f:
        f.write(b"\x89DRBWTS\n" + b"\xff" * 64)
    expect(ValueError, lambda: dribble.load_policy(sys.argv[2]), "weights file")
    expect(FileNotFoundError, lambda: dribble.load_policy(sys.argv[2] + ".missing"))
    print(f"refused {len(refused)} bad inputs")
    '''
)


def test_bad_inputs_never_crash_the_interpreter(trained, tmp_path):
    out = subprocess.run(
        [sys.executable, "-c", CHILD, str(trained), str(tmp_path / "corrupt.bin")],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert out.returncode == 0, out.stderr
    expected = CHILD.count("\nexpect(")
    assert expected >= 20
    assert f"refused {expected} bad inputs" in out.stdout, out.stdout + out.stderr
    assert "panicked" not in out.stderr
