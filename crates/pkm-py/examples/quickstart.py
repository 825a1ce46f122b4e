"""pkm from Python: the paper's study, then Tr1 on CF0 and on its optimized layout.

    python crates/pkm-py/examples/quickstart.py [--out DIR]

Prints Table 2's first row; with matplotlib installed, writes quickstart_tr1.png (det Φx and the
actuator forces along Tr1 on both layouts).
"""

import argparse
import pathlib

import numpy as np

import pkm


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=".", help="directory of the figure")
    ap.add_argument("--starts", type=int, default=None, help="starts per optimization (default: the study's)")
    args = ap.parse_args()

    robot = pkm.Robot.preset()
    results = pkm.study(robot, starts=args.starts, progress=lambda n: None)
    print("Σ F² (N²) of the 7-variable layouts, certified:")
    for name, e in results["exercises"].items():
        seven = e["7v"]
        print(f"  {name}: {seven['objective_N2']:.4e}  certified: {seven['certificate']['certified']}")

    tr1 = pkm.Trajectory.builtin("tr1")
    times, poses = tr1.sample(0.01)
    cf0 = pkm.Geometry.preset("cf0")
    best = pkm.Geometry.from_values(results["exercises"]["tr1"]["7v"]["geometry"])
    rows = {name: pkm.evaluate(robot, g, poses) for name, g in [("CF0", cf0), ("optimized", best)]}
    for name, out in rows.items():
        print(f"tr1 on {name}: det Φx from {out['det'].min():+.4f} to {out['det'].max():+.4f}, "
              f"max |F| {np.nanmax(np.abs(out['forces_N'])):.0f} N")

    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("(install matplotlib for the figure)")
        return
    fig, (ax1, ax2) = plt.subplots(2, 1, sharex=True, figsize=(8, 6))
    for name, out in rows.items():
        ax1.plot(times, out["det"], label=name)
        style = "-" if name == "optimized" else "--"
        for k in range(4):
            ax2.plot(times, out["forces_N"][:, k], style, color=f"C{k}", label=f"{name} f{k + 1}", lw=1)
    ax1.axhline(0, color="k", lw=0.5)
    ax1.set_ylabel("det Φx (m²)")
    ax1.legend()
    # CF0's forces explode near its singularity (xm = 0, t = 2.4 s): a symmetric log scale.
    ax2.set_yscale("symlog", linthresh=100)
    ax2.set_ylabel("actuator force (N)")
    ax2.set_xlabel("t (s)")
    ax2.legend(ncol=2, fontsize=7)
    path = pathlib.Path(args.out) / "quickstart_tr1.png"
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
