#!/usr/bin/python3
"""The paper's plane-strain compression test (Ono, Nishida & Kiyono 2006,
section 4.1, Fig. 4 and 6) from Python: run cases/compression_case1.json
and plot its two curves against the platen travel, axial stress and volume
change, with the closed-form peak 2 c cos(phi) / (1 - sin(phi)) of the
homogeneous unconfined plane-strain limit (docs/design.md section 4).

    /usr/bin/python3 python/examples/compression.py            # 5 s, about 1700 steps a second
    /usr/bin/python3 python/examples/compression.py --duration 1 -o short.png
    /usr/bin/python3 python/examples/compression.py --result out.h5   # plot a finished run

Run from the clone with PYTHONPATH=python, or after `pip install ./python`.
"""

import argparse
import math
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))


def closed_form_peak(case):
    m = case["materials"][0]
    phi = math.radians(m["friction_angle"])
    return 2 * m["cohesion"] * math.cos(phi) / (1 - math.sin(phi))


def run(case_path, duration, threads, output):
    import sphsoil

    case = sphsoil.Case.from_file(case_path)
    if duration is not None:
        case.set("stages[0].duration", duration).validate()

    def progress(p):
        print(f"\r  t = {p.time:.3f} / {p.end_time:.3f} s  step {p.step}  "
              f"({100 * p.fraction:.0f} %)", end="", file=sys.stderr, flush=True)

    with sphsoil.Simulation(case, threads=threads, output=output, progress=progress,
                            progress_interval=0.5) as sim:
        sim.run()
        print(file=sys.stderr)
        series = {n: sim.series(n) for n in ("axial_displacement", "axial_stress", "volume_change")}
        return series, case.to_dict(), sim.step


def from_result(path):
    import sphsoil

    with sphsoil.Result(path) as r:
        series = {n: r.series(n) for n in ("axial_displacement", "axial_stress", "volume_change")}
        return series, r.case, int(r.frame_time(-1)[1])


def plot(series, case, png):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ad_mm = 1e3 * series["axial_displacement"]
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(10, 4), constrained_layout=True)
    ax1.plot(ad_mm, 1e-3 * series["axial_stress"], label="SPH (platen reaction / width)")
    ax1.axhline(1e-3 * closed_form_peak(case), color="k", ls="--", lw=0.8,
                label=r"$2c\cos\phi/(1-\sin\phi)$")
    ax1.set_xlabel("axial displacement (mm)")
    ax1.set_ylabel("axial stress (kPa)")
    ax1.legend(loc="lower right")
    ax2.plot(ad_mm, 1e4 * series["volume_change"])
    ax2.axhline(0, color="k", lw=0.5)
    ax2.set_xlabel("axial displacement (mm)")
    ax2.set_ylabel(r"volume change ($10^{-4}$ m$^3$/m, + compression)")
    fig.suptitle(f"{case.get('name', 'compression')}: plane-strain compression")
    fig.savefig(png, dpi=120)
    plt.close(fig)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--case", default=os.path.join(ROOT, "cases", "compression_case1.json"))
    ap.add_argument("--duration", type=float, help="shorten the stage to this many seconds")
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--output", help="also write the HDF5 result here")
    ap.add_argument("--result", help="plot this result file instead of running")
    ap.add_argument("-o", "--png", default="compression.png")
    a = ap.parse_args(argv)
    if a.result:
        series, case, steps = from_result(a.result)
    else:
        series, case, steps = run(a.case, a.duration, a.threads, a.output)
    st, ad, vc = series["axial_stress"], series["axial_displacement"], series["volume_change"]
    i = int(st.argmax())
    ref = closed_form_peak(case)
    print(f"{steps} steps; peak axial stress {st[i]:.0f} Pa at {1e3 * ad[i]:.2f} mm "
          f"(closed form {ref:.0f} Pa, ratio {st[i] / ref:.3f}); largest compaction "
          f"{vc.max():.3e} m^3/m, final volume change {vc[-1]:.3e} m^3/m at {1e3 * ad[-1]:.1f} mm")
    plot(series, case, a.png)
    print(f"wrote {a.png}")


if __name__ == "__main__":
    main()
