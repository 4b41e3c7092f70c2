#!/usr/bin/python3
"""Peak axial stress of the plane-strain compression test against the
friction angle: a parameter study of five members, one libsphsoil run each,
compared with the closed form 2 c cos(phi) / (1 - sin(phi)) of the
homogeneous unconfined plane-strain limit (docs/design.md section 4).

The case is cases/compression_case1.json (dx = 0.05 m, 297 particles)
shortened to 1 s of platen travel (10 mm, 1 % axial strain; the peak comes
at 3.5-5 mm), so that a member takes about a second on one core.  With the
consistent formulation (docs/design.md section 2.10) the peak lies within
3 % of the homogeneous limit (-0.5 % to +1.1 % over these angles, measured):
tests/test_compression.c accepts 0.97 to 1.03 times the closed form for this
case, and so does this study.  Each angle is also driven through the material-point driver (the
same law without particles), which must give the closed form within 0.5 %.

    /usr/bin/python3 python/examples/friction_study.py                 # local pool
    /usr/bin/python3 python/examples/friction_study.py --local-cluster 2   # Dask, 2 workers
    /usr/bin/python3 python/examples/friction_study.py --scheduler tcp://host:8786
    ... --results-dir phi_study   # resumable: a second run reruns nothing
    ... --plot phi.png

The exit status is 1 when a member fails or leaves the tolerance.
"""

import argparse
import math
import os
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
CASE = os.path.join(ROOT, "cases", "compression_case1.json")
PHI = "materials[0].friction_angle"
ANGLES = [20.0, 25.0, 30.0, 35.0, 40.0]
DURATION = 1.0  # s of platen travel at 0.01 m/s
TOLERANCE = (0.97, 1.03)  # peak / closed form, as tests/test_compression.c


def closed_form(c, phi_deg):
    phi = math.radians(phi_deg)
    return 2 * c * math.cos(phi) / (1 - math.sin(phi))


def make_study(results_dir=None, angles=ANGLES, duration=DURATION):
    import sphsoil
    from sphsoil import study

    base = sphsoil.Case.from_file(CASE).set("stages[0].duration", duration)
    return study.Study(
        base,
        study.one_at_a_time({PHI: angles}),
        outputs={"peak": ("axial_stress", "max"),
                 "travel_at_peak": ("axial_displacement", "at_max_of:axial_stress")},
        results_dir=results_dir,
    )


def point_peak(material, phi_deg):
    """Peak of the same test on one material point: eps_yy driven, sigma_xx =
    sigma_xy = 0, eps_zz = 0 (as tests/test_compression.c)."""
    import sphsoil

    m = dict(material, friction_angle=phi_deg)
    p = sphsoil.MaterialPoint(m)
    peak = 0.0
    for _ in range(800):
        peak = max(peak, -p.step([0, -2.5e-5, 0, 0], [1, 0, 0, 1], [0, 0, 0, 0])[1])
    return peak


def report(table, material):
    c = material["cohesion"]
    lines = [" phi   SPH peak   point peak  closed form  SPH/closed  point err  travel at peak  status"]
    ok = True
    for r in table.records:
        phi = r["variant"][PHI]
        ref = closed_form(c, phi)
        pp = point_peak(material, phi)
        peak = r["values"].get("peak", math.nan)
        ratio = peak / ref
        within = (r["status"] == "ok" and TOLERANCE[0] < ratio < TOLERANCE[1]
                  and abs(pp - ref) < 0.005 * ref)
        ok &= within
        lines.append(f"{phi:4.0f}  {peak:9.0f}  {pp:11.0f}  {ref:11.0f}  {ratio:10.4f}  "
                     f"{(pp - ref) / ref:+9.2e}  {1e3 * r['values'].get('travel_at_peak', math.nan):11.2f} mm"
                     f"  {r['status'] if within else r['status'] + ' OUT OF TOLERANCE'}")
    return "\n".join(lines), ok


def plot(table, material, png):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    phi = table.parameter(PHI)
    fine = np.linspace(phi.min() - 2, phi.max() + 2, 100)
    c = material["cohesion"]
    fig, ax = plt.subplots(figsize=(5.5, 4), constrained_layout=True)
    ax.plot(fine, [1e-3 * closed_form(c, f) for f in fine], "k-", lw=1,
            label=r"$2c\cos\phi/(1-\sin\phi)$")
    ax.fill_between(fine, [1e-3 * TOLERANCE[0] * closed_form(c, f) for f in fine],
                    [1e-3 * TOLERANCE[1] * closed_form(c, f) for f in fine], color="0.9",
                    label="tolerance of the compression tests")
    ax.plot(phi, 1e-3 * table.values("peak"), "o", label="SPH, compression case 1")
    ax.set_xlabel("friction angle (deg)")
    ax.set_ylabel("peak axial stress (kPa)")
    ax.legend()
    fig.savefig(png, dpi=120)
    plt.close(fig)


def run(args):
    import json

    with open(CASE) as f:
        material = json.load(f)["materials"][0]
    s = make_study(args.results_dir)
    if args.local_cluster:
        import distributed

        with distributed.LocalCluster(n_workers=args.local_cluster, threads_per_worker=1,
                                      processes=True, dashboard_address=None) as cluster:
            table = s.run(scheduler=cluster.scheduler_address)
        where = f"a Dask LocalCluster of {args.local_cluster} worker processes"
    elif args.scheduler:
        table = s.run(scheduler=args.scheduler)
        where = f"Dask at {args.scheduler}"
    else:
        table = s.run(max_workers=args.workers)
        where = f"a local pool of {args.workers or 'all the'} worker processes"
    text, ok = report(table, material)
    print(f"compression case 1, {DURATION:g} s of platen travel, c = {material['cohesion']:g} Pa, "
          f"psi = {material['dilatancy_angle']:g} deg")
    print(text)
    print(f"{len(table.ran)} of {len(table)} members run on {where} in {table.wall_seconds:.1f} s")
    if args.plot:
        plot(table, material, args.plot)
        print(f"wrote {args.plot}")
    return 0 if ok else 1


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--workers", type=int, help="local pool size (default: the cores)")
    ap.add_argument("--local-cluster", type=int, metavar="N",
                    help="start a Dask LocalCluster of N worker processes and run there")
    ap.add_argument("--scheduler", help="run on the Dask scheduler at this address")
    ap.add_argument("--results-dir", help="keep one record per member here (resumable)")
    ap.add_argument("--plot", help="write the peak-against-phi figure here (PNG)")
    return run(ap.parse_args(argv))


if __name__ == "__main__":
    sys.exit(main())
